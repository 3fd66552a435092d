"""The hacksaw reproduction (paper IV-B, Fig. 8): a tiny sweep, its files, resuming, bad inputs."""

from __future__ import annotations

import json
import math
from dataclasses import replace

import numpy as np
import pytest
from typer.testing import CliRunner

from latr.cli import app
from latr.envs.tools.hacksaw import HacksawConfig
from latr.experiments import hacksaw_reproduction as hacksaw
from latr.experiments.hacksaw_reproduction import HacksawSettings, reproduce, summary_rows
from latr.experiments.latr_settings import LATR_TYPES
from latr.experiments.runner import DQNSettings, info_value, read_episodes
from latr.teachers.kinesthetic import PersonModel

runner = CliRunner()


@pytest.fixture(scope="module")
def tiny() -> HacksawSettings:
    """1 seed x 5 strokes of 20 frames; k = 1, m = 2, ir = inf: a teaching at e = 4."""
    return replace(
        HacksawSettings(),
        episodes=5,
        seeds=1,
        latr=HacksawSettings().latr.with_params(improve_threshold=math.inf, window=1, interval=2),
        dqn=replace(DQNSettings(), net_arch=(16, 16), learning_starts=40),
        env=HacksawConfig(n_frames=20, reward="oracle"),
        person=PersonModel(min_good_frames=0, min_depth=0.0),
        baseline_strokes=2,
    )


@pytest.fixture(scope="module")
def swept(tmp_path_factory, tiny):
    out = tmp_path_factory.mktemp("hacksaw") / "sweep"
    return reproduce(out, tiny, workers=2, show_progress=False)


def test_info_values_for_the_episode_log() -> None:
    info = {"depth_gain": np.float64(1e-3), "stroke": {"fell": True, "oracle_reward": 7}}
    assert info_value(info, "depth_gain") == 1e-3 and info_value(info, "stroke.fell") == 1
    assert info_value(info, "stroke.oracle_reward") == 7
    assert info_value(info, "stroke.judged") == "" and info_value(info, "nope.x") == ""
    assert info_value({"a": np.zeros(3), "b": math.nan, "c": "x"}, "a") == ""
    assert info_value({"b": math.nan}, "b") == "" and info_value({"c": "x"}, "c") == ""


def test_a_tiny_sweep_writes_fig8_summary_and_logs(swept, tiny) -> None:
    out = swept
    for name in ("fig8.png", "summary.csv", "summary.md", "settings.json"):
        assert (out / name).is_file(), name
    settings = json.loads((out / "settings.json").read_text())
    assert settings["experiment"] == "hacksaw" and settings["improve_threshold"] == "inf"
    assert settings["env"]["n_frames"] == 20 and settings["env"]["reward"] == "oracle"
    assert settings["classifier"] is None and settings["person"]["min_good_frames"] == 0
    assert settings["dqn"]["net_arch"] == [16, 16] and settings["window"] == 1
    latr = read_episodes(out / "runs" / "latr" / "seed0")
    dqn = read_episodes(out / "runs" / "dqn" / "seed0")
    assert len(latr["episode"]) == len(dqn["episode"]) == 5
    # the env's cut depth and the oracle's good frames per stroke are logged
    assert np.all(latr["depth_gain"] > 0) and np.all(dqn["depth_gain"] > 0)
    np.testing.assert_array_equal(latr["stroke.oracle_reward"], latr["reward"])  # oracle judge
    assert np.nansum(latr["requested"]) == 1 and np.nansum(latr["taught"]) == 1  # at e = 4
    assert latr["requested"][3] == 1 and latr["n_demo"][3] == tiny.n_demo_ini
    assert 0 <= latr["demo_accuracy"][-1] <= 1 and np.isnan(latr["demo_accuracy"][0])
    # LATR and DQN share everything until the first teaching
    np.testing.assert_array_equal(latr["reward"][:3], dqn["reward"][:3])
    rows = {r["algorithm"]: r for r in summary_rows(hacksaw.load_sweep(out, tiny), tiny)}
    assert rows["latr"]["requests"] == 1 and rows["latr"]["failed_teachings"] == 0
    assert rows["dqn"]["requests"] == 0 and rows["dqn"]["demo_accuracy"] == ""
    assert rows["latr"]["reward_early"] == pytest.approx(latr["reward"].mean(), abs=1e-4)
    assert rows["dqn"]["depth_late_mm"] == pytest.approx(1e3 * dqn["depth_gain"].mean(), abs=1e-4)
    text = (out / "summary.csv").read_text().splitlines()
    assert text[0].startswith("algorithm,seed,episodes,requests,taught,failed_teachings,")
    # the strokes on F_def alone, the reference of "did learning raise the cut?"
    base = json.loads((out / "baseline.json").read_text())
    assert base["strokes"] == 2 and base["judge"] == "oracle" and base["falls"] == 0
    assert 0 < base["depth_mm_mean"] < 1 and 0 <= base["reward_mean"] <= 20
    assert "F_def alone" in (out / "summary.md").read_text()
    assert len(text) == 3
    assert "| latr | 1 | 1 +- 0 |" in (out / "summary.md").read_text()
    summary = json.loads((out / "runs" / "latr" / "seed0" / "summary.json").read_text())
    assert summary["teacher"]["details"]["outcomes"]["stored"] == 1


def test_a_resume_redoes_nothing_finished_and_refuses_other_settings(swept, tiny) -> None:
    stamps = {
        a: (swept / "runs" / a / "seed0" / "summary.json").stat().st_mtime_ns
        for a in ("dqn", "latr")
    }
    (swept / "fig8.png").unlink()
    reproduce(swept, tiny, workers=1, show_progress=False)
    assert (swept / "fig8.png").is_file()
    for a, stamp in stamps.items():
        assert (swept / "runs" / a / "seed0" / "summary.json").stat().st_mtime_ns == stamp
    with pytest.raises(ValueError, match="other settings"):
        reproduce(swept, replace(tiny, episodes=6), workers=1, show_progress=False)
    # `latr plot` rewrites the sweep's figure and summary from its runs
    (swept / "summary.md").unlink()
    res = runner.invoke(app, ["plot", str(swept)])
    assert res.exit_code == 0, res.output
    assert (swept / "summary.md").is_file() and "fig8.png" in res.output


def test_summary_counts_failed_teachings(tiny) -> None:
    n = 6
    cols = {
        "episode": np.arange(1, n + 1.0),
        "reward": np.array([10, 20, 30, 40, 50, 60.0]),
        "success": np.zeros(n),
        "requested": np.array([0, 0, 0, 1, 0, 1.0]),
        "taught": np.array([0, 0, 0, 0, 0, 1.0]),
        "demo_accuracy": np.array([np.nan] * 5 + [0.25]),
        "wall_time": np.arange(1, n + 1.0),
        "depth_gain": np.full(n, 5e-4),
    }
    s = replace(tiny, early_episodes=2, late_episodes=3)
    (row,) = summary_rows({"latr": [(3, cols)]}, s)
    assert (row["seed"], row["requests"], row["taught"], row["failed_teachings"]) == (3, 2, 1, 1)
    assert row["reward_early"] == 15.0 and row["reward_late"] == 50.0
    assert row["depth_late_mm"] == 0.5 and math.isnan(row["good_frames_early"])
    assert row["demo_accuracy"] == 0.25 and row["s_per_episode"] == 1.0


def test_missing_classifier_weights_are_refused_with_the_regenerate_hint(tmp_path, tiny) -> None:
    settings = replace(
        tiny, env=replace(tiny.env, reward="classifier", classifier_path=str(tmp_path / "none"))
    )
    with pytest.raises(ValueError, match=r"latr sound train.*--reward oracle"):
        reproduce(tmp_path / "sweep", settings, workers=1, show_progress=False)
    assert not (tmp_path / "sweep").exists()


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"episodes": 0}, "episodes must be an integer >= 1, got 0"),
        ({"seeds": 0}, "seeds must be an integer >= 1"),
        ({"improve_threshold": -1.0}, r"ir must be a number in \[0, inf\]"),
        ({"improve_threshold": math.nan}, "ir must be a number in"),
        ({"n_demo_ini": -1.0}, "n_demo_ini must be a finite number >= 0"),
        ({"window": 0}, "window k must be an integer >= 1"),
        ({"first_seed": -1}, "first_seed must be an integer >= 0"),
        ({"latr": {"window": 5}}, "latr must be a LATRConfig"),
    ],
)
def test_bad_settings_are_refused(tiny, change, message) -> None:
    own = {k: v for k, v in change.items() if k not in LATR_TYPES}
    latr = {k: v for k, v in change.items() if k in LATR_TYPES}
    with pytest.raises(ValueError, match=message):
        replace(tiny, **own, **({"latr": tiny.latr.with_params(**latr)} if latr else {}))


def test_the_paper_settings_and_the_quick_version() -> None:
    s = HacksawSettings()
    assert (s.episodes, s.seeds, s.window, s.interval) == (110, 3, 5, 5)
    assert s.dqn.net_arch == (150, 150) and s.dqn.epsilon == 0.2 and s.dqn.gamma == 0.95
    assert [(k.algo, k.seed) for k in s.runs()][:2] == [("dqn", 0), ("latr", 0)]
    q = HacksawSettings.quick()
    assert (q.episodes, q.seeds) == (8, 1) and len(q.runs()) == 2


# ------------------------------------------------------------------ the command line
def _refused(args, root, *expected):
    before = sorted(root.rglob("*"))
    res = runner.invoke(app, [str(a) for a in args])
    assert res.exit_code == 2, res.output
    lines = res.output.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), res.output
    for text in expected:
        assert text in lines[0], (text, lines[0])
    assert sorted(root.rglob("*")) == before


def test_the_command_refuses_bad_inputs_with_one_line(tmp_path) -> None:
    (tmp_path / "file").write_text("x")
    cmd = ["reproduce", "hacksaw", "--quick", "--out"]
    _refused([*cmd, tmp_path / "file"], tmp_path, "--out", "is an existing file")
    _refused([*cmd, tmp_path / "file" / "s"], tmp_path, "lies below the file")
    _refused([*cmd, tmp_path / "s", "--reward", "ears"], tmp_path, "valid: oracle, classifier")
    _refused([*cmd, tmp_path / "s", "--ir", "-1"], tmp_path, "ir must be a number in [0, inf]")
    _refused([*cmd, tmp_path / "s", "--n-demo-ini", "-1"], tmp_path, "n_demo_ini must be")
    other = tmp_path / "other"
    other.mkdir()
    (other / "settings.json").write_text(json.dumps({"experiment": "hacksaw"}))
    _refused([*cmd, other, "--reward", "oracle"], tmp_path, "other settings")


def test_the_command_defaults_to_the_classifier_and_passes_overrides(monkeypatch, tmp_path):
    seen = {}

    def fake(out, settings, workers=None, show_progress=True, cluster=None):
        seen.update(settings=settings, workers=workers)
        out.mkdir()
        (out / "summary.md").write_text("table\n")
        return out

    monkeypatch.setattr(hacksaw, "reproduce", fake)
    out = tmp_path / "s"
    args = ["reproduce", "hacksaw", "--out", str(out), "--seeds", "2", "--episodes", "7"]
    res = runner.invoke(app, [*args, "--workers", "1", "--ir", "10", "--no-dqn"])
    assert res.exit_code == 0, res.output
    s = seen["settings"]
    assert s.env.reward == "classifier" and seen["workers"] == 1
    assert (s.seeds, s.episodes, s.improve_threshold, s.include_dqn) == (2, 7, 10.0, False)
    assert s.window == 5 and "table" in res.output


def test_the_package_classifier_is_named_not_located() -> None:
    # a sweep's settings.json must not depend on where the checkout lies
    prov = hacksaw.classifier_provenance(HacksawConfig(reward="classifier"))
    assert prov is not None and prov["path"] == hacksaw.PACKAGE_WEIGHTS
    assert len(prov["weights_sha256"]) == 64
    assert hacksaw.classifier_provenance(HacksawConfig(reward="oracle")) is None
