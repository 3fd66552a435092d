import json
import math
import os
import signal
import subprocess
import sys
import time
from dataclasses import replace

import numpy as np
import pytest

from latr.experiments.latr_settings import LATR_TYPES
from latr.experiments.pendulum_results import (
    PendulumSettings,
    load_settings,
    requests_summary,
    settings_from_dict,
    table1_markdown,
    table1_rows,
)
from latr.experiments.pendulum_sweep import reproduce
from latr.experiments.runner import DQNSettings, read_episodes
from latr.experiments.sweep import moving_average


@pytest.fixture(scope="module")
def tiny():
    return replace(
        PendulumSettings(),
        episodes=12,
        seeds=1,
        irs=(math.inf,),
        latr=PendulumSettings().latr.with_params(window=1, interval=2),
        dqn=replace(DQNSettings(), net_arch=(16, 16), learning_starts=50),
    )


def test_moving_average_by_hand():
    np.testing.assert_allclose(moving_average(np.array([1, 3, 5, 7.0]), 2), [1, 2, 4, 6])


def test_reproduce_writes_and_resumes(tmp_path, tiny):
    out = reproduce(tmp_path / "sweep", tiny, workers=2, show_progress=False)
    for name in ("fig3.png", "table1.csv", "table1.md", "settings.json"):
        assert (out / name).is_file()
    assert settings_from_dict(json.loads((out / "settings.json").read_text())) == tiny
    latr = read_episodes(out / "runs" / "latr_irinf" / "seed0")
    assert len(latr["episode"]) == 12
    # k = 1, m = 2, ir = inf: requests at e = 4, 6, 8, 10, 12
    assert np.nansum(latr["requested"]) == 5
    dqn = read_episodes(out / "runs" / "dqn" / "seed0")
    assert np.all(np.isnan(dqn["requested"]))
    rows = {r["algorithm"]: r for r in table1_rows({"dqn": [dqn], "latr_irinf": [latr]}, tiny)}
    assert rows["latr_irinf"]["requests_mean"] == 5.0 and rows["dqn"]["requests_mean"] == 0.0
    assert rows["dqn"]["paper_requests"] == ""  # the paper's counts are over 750 episodes
    assert "are not shown" in (out / "table1.md").read_text()
    full = table1_rows({"dqn": [dqn]}, replace(tiny, episodes=750))
    assert full[0]["paper_requests"] == 0.0
    assert "dqn: runs  1, requests 0.0 (paper n/a)" in requests_summary(out, tiny)
    assert "(paper 0.0)" in requests_summary(out, replace(tiny, episodes=750))
    assert "| latr_irinf | 1 | 5.0 +- 0.0 |" in (out / "table1.md").read_text()
    # resuming skips finished runs
    stamp = (out / "runs" / "dqn" / "seed0" / "summary.json").stat().st_mtime_ns
    reproduce(out, tiny, workers=1, show_progress=False)
    assert (out / "runs" / "dqn" / "seed0" / "summary.json").stat().st_mtime_ns == stamp
    # another sweep's settings in the same directory is refused
    with pytest.raises(ValueError, match="other settings or another teacher"):
        reproduce(out, replace(tiny, episodes=13), workers=1, show_progress=False)


def test_table1_markdown_shows_paper_values(tiny):
    rows = [
        {
            "algorithm": "latr_ir1.0",
            "runs": 2,
            "requests_mean": 50.0,
            "requests_std": 3.0,
            "paper_requests": 59.3,
            "success_rate": 0.5,
            "success_last100": 0.9,
        }
    ]
    assert "| latr_ir1.0 | 2 | 50.0 +- 3.0 | 59.3 | 0.5 | 0.9 |" in table1_markdown(rows, tiny)


def test_sensitivity_table(tmp_path):
    from latr.experiments.pendulum_sensitivity import sensitivity

    out = sensitivity(
        tmp_path, grid=((2.0, 1.0), (1.0, 0.0)), seeds=1, episodes=6, workers=2, show_progress=False
    )
    text = (out / "sensitivity.md").read_text()
    assert "| 2 | 1 |" in text and "| 1 | 0 |" in text
    assert (out / "sensitivity.png").is_file()
    assert (out / "ndemo2_rd1" / "runs" / "latr_ir1.0" / "seed0" / "episodes.csv").is_file()


def _listing(root):
    return sorted(str(p.relative_to(root)) for p in root.rglob("*"))


@pytest.mark.parametrize("workers", [0, -2, 1.5])
def test_bad_workers_are_refused_before_anything_is_written(tmp_path, tiny, workers):
    with pytest.raises(ValueError, match=r"workers must be an integer >= 1 \(or None"):
        reproduce(tmp_path / "sweep", tiny, workers=workers, show_progress=False)
    assert _listing(tmp_path) == []


def test_an_unwritable_out_is_refused_before_anything_is_written(tmp_path, tiny):
    (tmp_path / "file").write_text("x")
    with pytest.raises(ValueError, match="is an existing file, not a directory"):
        reproduce(tmp_path / "file", tiny, workers=1, show_progress=False)
    with pytest.raises(ValueError, match="lies below the file"):
        reproduce(tmp_path / "file" / "sweep", tiny, workers=1, show_progress=False)
    assert _listing(tmp_path) == ["file"]


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"episodes": 0}, "episodes must be >= 1, got 0"),
        ({"seeds": 0}, "seeds must be >= 1, got 0"),
        ({"irs": (-1.0,)}, r"ir must be a number >= 0 \(or inf\), got \[-1.0\]"),
        ({"irs": (math.nan,)}, "ir must be a number >= 0"),
        ({"irs": (), "include_dqn": False}, "nothing to run"),
        ({"n_demo_ini": -1.0}, "n_demo_ini must be a finite number >= 0"),
        ({"window": 0}, "window k must be an integer >= 1"),
        ({"latr": None}, "latr must be a LATRConfig"),
    ],
)
def test_bad_settings_are_refused(tiny, change, message):
    own = {k: v for k, v in change.items() if k not in LATR_TYPES}
    latr = {k: v for k, v in change.items() if k in LATR_TYPES}
    with pytest.raises(ValueError, match=message):
        replace(tiny, **own, **({"latr": tiny.latr.with_params(**latr)} if latr else {}))


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"gamma": 1.5}, r"gamma must lie in \(0, 1\], got 1.5"),
        ({"epsilon": -0.1}, r"epsilon must lie in \[0, 1\]"),
        ({"activation": "gelu"}, r"activation 'gelu' unknown; valid: \['relu', 'tanh'\]"),
        ({"net_arch": ()}, "net_arch must be layer sizes >= 1"),
        ({"batch_size": 0}, "batch_size must be >= 1"),
        ({"gradient_steps": 0}, "gradient_steps must be >= 1 or -1"),
    ],
)
def test_bad_dqn_settings_are_refused(change, message):
    with pytest.raises(ValueError, match=message):
        replace(DQNSettings(), **change)


def _settings_file(tmp_path, edit):
    d = json.loads(json.dumps(PendulumSettings().to_dict()))
    edit(d)
    path = tmp_path / "settings.json"
    path.write_text(json.dumps(d))
    return path


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        (lambda d: d.pop("irs"), "missing key(s) irs"),
        (lambda d: d["dqn"].pop("gamma"), "missing key(s) dqn.gamma"),
        (lambda d: d.update(colour="red"), "unknown key(s) colour"),
        (lambda d: d.update(irs=5), "'irs' must be a list of numbers, got 5"),
        (lambda d: d.update(episodes="ten"), "'episodes' must be an integer, got 'ten'"),
        (lambda d: d.update(seeds=2.5), "'seeds' must be an integer, got 2.5"),
        (lambda d: d.update(include_dqn=1), "'include_dqn' must be true or false, got 1"),
        (lambda d: d["dqn"].update(gamma="x"), "'dqn.gamma' must be a number, got 'x'"),
        (lambda d: d["dqn"].update(net_arch=[150, "a"]), "'dqn.net_arch' must be a list of int"),
        (lambda d: d.update(dqn=[]), "dqn must be an object"),
        (lambda d: d["estimator"].update(features="x"), "features must be 'delta' or 'concat'"),
        (lambda d: d.update(episodes=0), "episodes must be >= 1"),
    ],
)
def test_corrupt_settings_json_is_named(tmp_path, edit, message):
    path = _settings_file(tmp_path, edit)
    with pytest.raises(ValueError) as err:
        load_settings(path)
    assert str(err.value).startswith(f"{path} is not a sweep's settings: ")
    assert message in str(err.value)


def test_settings_round_trip_and_a_corrupt_file_refuses_a_resume(tmp_path, tiny):
    assert settings_from_dict(json.loads(json.dumps(tiny.to_dict()))) == tiny
    path = _settings_file(tmp_path, lambda d: None)
    assert load_settings(tmp_path) == PendulumSettings()
    _settings_file(tmp_path, lambda d: d.update(backend="fast"))  # a fast sweep's, for its results
    assert load_settings(tmp_path) == PendulumSettings()
    path = _settings_file(tmp_path, lambda d: None)
    path.write_text("{oops")
    with pytest.raises(ValueError, match=r"settings.json is not valid JSON"):
        reproduce(tmp_path, tiny, workers=1, show_progress=False)
    assert _listing(tmp_path) == ["settings.json"]


def _cli(*args):
    return [sys.executable, "-c", "from latr.cli import main; main()", *args]


def test_an_interrupted_sweep_resumes_and_redoes_the_killed_run_from_scratch(tmp_path):
    from typer.testing import CliRunner

    from latr.cli import app

    args = ["reproduce", "pendulum", "--quick", "--seeds", "1", "--episodes", "20", "--ir", "10"]
    args += ["--n-demo-ini", "2", "--decay-ratio", "1", "--workers", "1", "--out"]
    out = tmp_path / "killed"
    done, killed = out / "runs" / "dqn" / "seed0", out / "runs" / "latr_ir10.0" / "seed0"
    proc = subprocess.Popen(
        _cli(*args, str(out)),
        start_new_session=True,  # its worker processes share its group: kill them all
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    try:
        deadline = time.monotonic() + 120
        while not ((done / "summary.json").exists() and list(killed.glob("tb/events.*"))):
            assert proc.poll() is None, "the sweep ended before it could be interrupted"
            assert time.monotonic() < deadline, "the sweep did not start its second run"
            time.sleep(0.01)
        os.killpg(proc.pid, signal.SIGKILL)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()
    assert not (killed / "summary.json").exists()  # interrupted mid-run, for real
    (old_events,) = killed.glob("tb/events.*")
    kept = {p: p.stat().st_mtime_ns for p in done.rglob("*")}

    runner = CliRunner()
    res = runner.invoke(app, [*args, str(out)])
    assert res.exit_code == 0, res.output
    assert {p: p.stat().st_mtime_ns for p in done.rglob("*")} == kept  # the finished run: kept
    (new_events,) = killed.glob("tb/events.*")  # the killed one: redone from an empty dir
    assert new_events != old_events and not old_events.exists()
    assert (killed / "summary.json").is_file()

    fresh = tmp_path / "uninterrupted"
    res = runner.invoke(app, [*args, str(fresh)])
    assert res.exit_code == 0, res.output
    assert "latr_ir10.0: runs  1" in res.output and (fresh / "fig3.png").is_file()
    assert (out / "table1.csv").read_text() == (fresh / "table1.csv").read_text()
    assert (out / "table1.md").read_text() == (fresh / "table1.md").read_text()
