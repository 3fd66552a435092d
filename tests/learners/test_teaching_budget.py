"""The teaching budget (most requests, most teacher's time) and the teaching log's cost."""

import math

import gymnasium as gym
import pytest
from typer.testing import CliRunner

from latr.cli import app
from latr.envs import ENV_ID
from latr.experiments.runner import TrainSpec, run_training
from latr.learners.sb3 import LATRDQN, LATRConfig, LATRError, learn_episodes


def _config(**budget):
    # k = 1, m = 2, ir = inf: a request at every even episode from e = 4
    return LATRConfig(window=1, interval=2, improve_threshold=math.inf, n_demo_ini=1, **budget)


def test_max_requests_is_never_exceeded_and_is_logged(dqn_kwargs, teacher, caplog):
    model = LATRDQN(
        "MlpPolicy",
        gym.make(ENV_ID),
        latr_config=_config(max_requests=2),
        teacher=teacher,
        **dqn_kwargs,
    )
    with caplog.at_level("WARNING", logger="latr.learners.sb3"):
        learn_episodes(model, 10)
    h = model.latr.history
    assert [r.episode for r in h if r.requested] == [4, 6]  # 8 and 10 are declined
    assert model.latr.n_requests == 2
    assert sum("teaching budget is spent (2 of 2 requests)" in m for m in caplog.messages) == 1
    assert all(ev.seconds > 0 for ev in model.latr.events)  # the teacher's time is recorded
    assert model.latr.teaching_seconds == pytest.approx(sum(ev.seconds for ev in model.latr.events))


def test_a_time_budget_stops_requests_once_spent(dqn_kwargs, teacher):
    model = LATRDQN(
        "MlpPolicy",
        gym.make(ENV_ID),
        latr_config=_config(max_teaching_seconds=0.0),
        teacher=teacher,
        **dqn_kwargs,
    )
    learn_episodes(model, 8)
    assert model.latr.n_requests == 0  # no time at all: never asks
    unlimited = _config()
    assert unlimited.max_requests is None and unlimited.max_teaching_seconds is None


@pytest.mark.parametrize(
    "budget", [{"max_requests": -1}, {"max_requests": 1.5}, {"max_teaching_seconds": -2.0}]
)
def test_bad_budgets_are_refused(budget):
    with pytest.raises(LATRError, match=next(iter(budget))):
        _config(**budget)


def test_runs_log_their_teachings_and_the_report_sums_them(tmp_path, teacher):
    spec = TrainSpec(
        ENV_ID,
        "dqn",
        _config(max_requests=3),
        seed=1,
        episodes=9,
        tensorboard=False,
        save_agent=False,
    )
    run = tmp_path / "sweep" / "latr" / "seed1"
    summary = run_training(spec, run, teacher)
    lines = (run / "teachings.csv").read_text().splitlines()
    assert lines[0] == "episode,outcome,transitions,demo_return,source,seconds"
    assert len(lines) == 1 + 3 and summary["requests"] == 3
    assert summary["teaching_seconds"] > 0
    out = CliRunner().invoke(app, ["report", "teaching", str(tmp_path / "sweep")])
    assert out.exit_code == 0, out.output
    assert "latr/SparseCartPole-v0 | 3 | 3 | 0 | 600 |" in out.output  # 3 x 200 frames
    bad = CliRunner().invoke(app, ["report", "teaching", str(tmp_path / "nothing")])
    assert bad.exit_code == 2 and "not a directory" in bad.output
    (tmp_path / "empty").mkdir()
    bad = CliRunner().invoke(app, ["report", "teaching", str(tmp_path / "empty")])
    assert bad.exit_code == 2 and "no teachings.csv" in bad.output


def test_train_takes_the_budget_on_the_command_line(tmp_path):
    out = tmp_path / "run"
    args = ["train", "--out", str(out), "--episodes", "9", "--k", "1", "--m", "2", "--ir", "inf"]
    res = CliRunner().invoke(app, [*args, "--max-requests", "1"])
    assert res.exit_code == 0, res.output
    assert len((out / "teachings.csv").read_text().splitlines()) == 2  # header + 1 request
    bad = CliRunner().invoke(
        app, [*args[:2], str(tmp_path / "b"), *args[3:], "--max-requests", "-1"]
    )
    assert bad.exit_code == 2


def test_overwrite_replaces_the_teaching_log_too(tmp_path):
    out = tmp_path / "run"
    args = ["train", "--out", str(out), "--episodes", "5", "--k", "1", "--m", "2", "--ir", "inf"]
    assert CliRunner().invoke(app, args).exit_code == 0
    again = CliRunner().invoke(app, [*args, "--ir", "none", "--overwrite"])  # a plain run now
    assert again.exit_code == 0, again.output
    assert not (out / "teachings.csv").exists()
