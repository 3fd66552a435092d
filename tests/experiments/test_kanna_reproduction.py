"""The kanna reproduction (paper IV-C, Fig. 11): a tiny sweep, its files, resuming, bad inputs."""

from __future__ import annotations

import json
import math
from dataclasses import replace

import numpy as np
import pytest
from typer.testing import CliRunner

from latr.cli import app
from latr.envs.tools.kanna import KannaConfig
from latr.experiments.kanna_reproduction import (
    KannaSettings,
    kanna_latr,
    reproduce,
    results_settings,
    summary_rows,
)
from latr.experiments.runner import DQNSettings, read_episodes
from latr.experiments.sweep import finished_runs


@pytest.fixture(scope="module")
def tiny() -> KannaSettings:
    """1 seed x 5 strokes of 20 frames; k = 1, m = 2, ir = inf: a teaching at e = 4."""
    return replace(
        KannaSettings(),
        episodes=5,
        seeds=1,
        latr=kanna_latr().with_params(improve_threshold=math.inf, window=1, interval=2),
        dqn=replace(DQNSettings(), net_arch=(16, 16), learning_starts=40),
        env=KannaConfig(n_frames=20),
        smooth=2,
        early_episodes=2,
        final_episodes=2,
    )


@pytest.fixture(scope="module")
def swept(tmp_path_factory, tiny):
    out = tmp_path_factory.mktemp("kanna") / "sweep"
    return reproduce(out, tiny, workers=2, show_progress=False)


def test_a_tiny_sweep_writes_fig11_summary_and_logs(swept, tiny) -> None:
    out = swept
    for name in ("fig11.png", "summary.csv", "summary.md", "settings.json"):
        assert (out / name).is_file(), name
    settings = json.loads((out / "settings.json").read_text())
    assert settings["experiment"] == "kanna" and settings["improve_threshold"] == "inf"
    assert settings["window"] == 1 and settings["env"]["n_frames"] == 20
    assert settings["person"]["intent_left"] == [17.0, 21.0]
    latr = read_episodes(out / "runs" / "latr" / "seed0")
    dqn = read_episodes(out / "runs" / "dqn" / "seed0")
    assert len(latr["episode"]) == len(dqn["episode"]) == 5
    assert np.all(np.isin(latr["reward"], (-1.0, 1.0)))  # one verdict per stroke
    assert np.all(latr["stroke.shaving_length"] >= 0) and np.all(latr["stroke.fell"] == 0)
    assert latr["requested"][3] == 1  # the check at e = 4 (ir = inf asks)
    np.testing.assert_array_equal(latr["reward"][:3], dqn["reward"][:3])  # same until then
    rows = {r["algorithm"]: r for r in summary_rows(finished_runs(tiny.runs(), out), tiny)}
    assert rows["latr"]["requests"] == int(np.nansum(latr["requested"]))
    assert rows["latr"]["taught"] + rows["latr"]["rejected_teachings"] == rows["latr"]["requests"]
    assert rows["dqn"]["requests"] == 0 and rows["dqn"]["demo_accuracy"] == ""
    success = (latr["reward"] > 0).astype(float)
    assert rows["latr"]["final_success"] == pytest.approx(success[-2:].mean())
    assert rows["latr"]["peak_success"] >= rows["latr"]["final_success"]
    header = (out / "summary.csv").read_text().splitlines()[0]
    assert header.startswith("algorithm,seed,episodes,requests,taught,rejected_teachings,")
    assert "32 requests" in (out / "summary.md").read_text()
    summary = json.loads((out / "runs" / "latr" / "seed0" / "summary.json").read_text())
    assert summary["teacher"]["class"] == "KannaTeacher"


def test_a_resume_redoes_nothing_and_refuses_other_settings(swept, tiny) -> None:
    stamp = (swept / "runs" / "latr" / "seed0" / "summary.json").stat().st_mtime_ns
    (swept / "fig11.png").unlink()
    reproduce(swept, tiny, workers=1, show_progress=False)
    assert (swept / "fig11.png").is_file()
    assert (swept / "runs" / "latr" / "seed0" / "summary.json").stat().st_mtime_ns == stamp
    with pytest.raises(ValueError, match="other settings"):
        reproduce(swept, replace(tiny, episodes=6), workers=1, show_progress=False)
    shape = results_settings(swept)
    assert (shape.episodes, shape.seeds, shape.smooth) == (5, 1, 2)


@pytest.mark.parametrize(
    ("sweep_dir", "dqn_changes"),
    [("", {}), ("one_step", {"n_steps": 1}), ("double_dqn", {"n_steps": 1, "double": True})],
)
def test_the_committed_sweeps_still_resume(sweep_dir, dqn_changes) -> None:
    """Each committed sweep's settings are what its command writes.

    ``docs/results/kanna``: ``KannaSettings()``; ``one_step/`` and ``double_dqn/``: with
    ``--n-steps 1`` (and ``--double-dqn``).
    """
    from dataclasses import replace
    from pathlib import Path

    from latr.experiments import sweep

    committed = (
        Path(__file__).parents[2] / "docs" / "results" / "kanna" / sweep_dir / "settings.json"
    )
    s = KannaSettings()
    s = replace(s, dqn=replace(s.dqn, **dqn_changes))
    wanted = {"experiment": "kanna", **s.to_dict()}
    wanted["warmup_actions"] = sweep.WARMUP_ACTIONS
    assert json.loads(committed.read_text()) == json.loads(json.dumps(wanted))


def test_bad_settings_and_options_are_refused(tmp_path) -> None:
    with pytest.raises(ValueError, match="episodes"):
        KannaSettings(episodes=0)
    with pytest.raises(ValueError, match="first_seed"):
        KannaSettings(first_seed=-1)
    res = CliRunner().invoke(app, ["reproduce", "kanna", "--out", str(tmp_path), "--ir", "-1"])
    assert res.exit_code != 0 and "ir" in res.output


def test_double_dqn_and_the_plan_are_chosen_from_the_command_line(tmp_path, monkeypatch) -> None:
    import latr.experiments.kanna_reproduction as kanna

    chosen = []

    def fake(out, settings, **kwargs):
        chosen.append(settings)
        (out / "summary.md").write_text("summary")

    monkeypatch.setattr(kanna, "reproduce", fake)
    for flag, double in (("--double-dqn", True), ("--no-double-dqn", False)):
        res = CliRunner().invoke(app, ["reproduce", "kanna", "--out", str(tmp_path), flag])
        assert res.exit_code == 0, res.output
        assert chosen[-1].dqn.double is double and chosen[-1].dqn.gamma == 0.99
        assert chosen[-1].env.observe_plan is False and chosen[-1].dqn.n_steps == 20
    args = ["reproduce", "kanna", "--out", str(tmp_path), "--observe-plan", "--n-steps", "1"]
    res = CliRunner().invoke(app, args)
    assert res.exit_code == 0, res.output
    assert chosen[-1].env.observe_plan is True and chosen[-1].dqn.double is False
    assert chosen[-1].dqn.n_steps == 1 and chosen[-1].latr.demo_labels == "estimator"
    args = ["reproduce", "kanna", "--out", str(tmp_path), "--demo-labels", "hidden"]
    assert CliRunner().invoke(app, args).exit_code == 0
    assert chosen[-1].latr.demo_labels == "hidden"
    args = ["reproduce", "kanna", "--out", str(tmp_path), "--demo-labels", "true"]
    res = CliRunner().invoke(app, args)
    assert res.exit_code == 2 and "valid: estimator, hidden" in res.output
