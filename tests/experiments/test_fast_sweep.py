"""The pendulum sweep on the fast backend: same layout and results files, its own settings."""

import json
import math
from dataclasses import replace

import pytest

from latr.experiments.fast_sweep import batches
from latr.experiments.pendulum_results import PendulumSettings
from latr.experiments.pendulum_sweep import reproduce
from latr.experiments.runner import DQNSettings, read_episodes
from latr.experiments.sweep_bench import ThroughputRow, format_sweep_bench


def test_batches_deal_every_algorithm_into_every_batch():
    from latr.experiments.sweep import RunKey

    runs = [RunKey(a, s) for s in range(3) for a in ("dqn", "latr")]  # seed-major, as sweeps
    dealt = batches(runs, workers=2, most=20)
    assert [[(k.algo, k.seed) for k in b] for b in dealt] == [
        [("dqn", 0), ("dqn", 2), ("latr", 1)],
        [("dqn", 1), ("latr", 0), ("latr", 2)],
    ]
    assert [len(b) for b in batches(runs, workers=1, most=4)] == [3, 3]
    assert batches([], workers=2) == []


def test_a_tiny_sweep_on_the_fast_backend(tmp_path):
    tiny = replace(
        PendulumSettings(),
        episodes=6,
        seeds=1,
        irs=(math.inf,),
        latr=PendulumSettings().latr.with_params(window=1, interval=2),
        dqn=replace(DQNSettings(), net_arch=(16, 16), learning_starts=50, buffer_size=2000),
    )
    out = reproduce(tmp_path / "s", tiny, workers=1, show_progress=False, backend="fast")
    assert json.loads((out / "settings.json").read_text())["backend"] == "fast"
    for algo in ("dqn", "latr_ir" + str(math.inf)):
        run = out / "runs" / algo / "seed0"
        summary = json.loads((run / "summary.json").read_text())
        assert summary["backend"] == "fast" and summary["episodes"] == 6
        cols = read_episodes(run)
        assert list(cols["episode"]) == [1, 2, 3, 4, 5, 6]
    latr = read_episodes(out / "runs" / f"latr_ir{math.inf}" / "seed0")
    assert list(latr["requested"]) == [0, 0, 0, 1, 0, 1]  # k = 1, m = 2: e = 4, 6
    assert (out / "table1.md").is_file() and (out / "fig3.png").is_file()
    # a sweep resumes only with the backend that began it
    with pytest.raises(ValueError, match="other settings, teacher or backend"):
        reproduce(tmp_path / "s", replace(tiny, episodes=7), workers=1, backend="fast")
    with pytest.raises(ValueError, match="other settings"):
        reproduce(tmp_path / "s", tiny, workers=1, show_progress=False)
    with pytest.raises(ValueError, match="unknown backend 'spark'; valid: sb3, fast, ray"):
        reproduce(tmp_path / "t", tiny, workers=1, backend="spark")


def test_the_fast_backend_refuses_settings_it_does_not_run(tmp_path):
    s = replace(PendulumSettings.quick(), dqn=replace(DQNSettings(), gradient_steps=2))
    with pytest.raises(ValueError, match="one update per frame"):
        reproduce(tmp_path / "s", s, workers=1, backend="fast")
    assert not (tmp_path / "s").exists()


def test_the_sweep_bench_table_ends_with_the_ratio():
    rows = [
        ThroughputRow("SB3 DQN.train", 1, 1.0, 800.0),
        ThroughputRow("raw PyTorch, 1 run", 1, 1.0, 900.0),
        ThroughputRow("fast backend, R = 20", 20, 1.0, 4880.0),
    ]
    text = format_sweep_bench(rows)
    assert text.splitlines()[-1] == "fast backend: 6.1x SB3 (R = 20)"
    assert "raw PyTorch: 1.1x SB3" in text and "6.10" in text
