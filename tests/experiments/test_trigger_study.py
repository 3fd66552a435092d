import csv
from dataclasses import replace

import pytest

from latr.experiments.pendulum_results import PendulumSettings
from latr.experiments.pendulum_sweep import reproduce
from latr.experiments.runner import DQNSettings
from latr.experiments.trigger_study import (
    TriggerStudySettings,
    measured_rows,
    run_study,
    stationary_rows,
)


def _rows(settings):
    return {
        (r["rule"], r["comparison"], r["ir"], r["success_rate"]): r["requests_mean"]
        for r in stationary_rows(settings)
    }


def test_stationary_extremes_worked_by_hand():
    # 60 episodes, k = m = 5: checks at e = 15, 20, ..., 60 -> 10 checks
    s = TriggerStudySettings(episodes=60, success_rates=(0.0, 1.0), sequences=3)
    rows = _rows(s)
    for p in (0.0, 1.0):  # constant rewards: every ratio is exactly 1
        assert rows[("paper", "<=", 1.0, p)] == 10  # a tie is a request under <=
        assert rows[("paper", "<", 1.0, p)] == 0  # and is not under <
        assert rows[("paper", "<=", 0.5, p)] == 0
        assert rows[("paper", "<", 10.0, p)] == 10


def test_stationary_middle_is_seeded_and_ordered():
    s = TriggerStudySettings(episodes=200, success_rates=(0.5,), sequences=50)
    a, b = _rows(s), _rows(s)
    assert a == b
    for comp in ("<=", "<"):
        assert a[("paper", comp, 0.5, 0.5)] < a[("paper", comp, 1.0, 0.5)]
        assert a[("paper", comp, 1.0, 0.5)] < a[("paper", comp, 10.0, 0.5)]
        # ties are rare with mixed rewards, but a strict test never asks more
        assert a[("paper", "<", 1.0, 0.5)] <= a[("paper", "<=", 1.0, 0.5)]


def test_bad_settings():
    with pytest.raises(ValueError, match=r"\[0, 1\]"):
        TriggerStudySettings(success_rates=(1.5,))


@pytest.fixture(scope="module")
def sweep(tmp_path_factory):
    settings = replace(
        PendulumSettings(),
        episodes=24,
        seeds=1,
        irs=(1.0,),
        include_dqn=False,
        latr=PendulumSettings().latr.with_params(window=1, interval=2),
        dqn=replace(DQNSettings(), net_arch=(16, 16), learning_starts=50),
    )
    return reproduce(tmp_path_factory.mktemp("s") / "sweep", settings, 1, show_progress=False)


def test_replay_of_a_real_run_matches_its_log(sweep, tmp_path):
    (row,) = measured_rows(sweep)
    assert row["ir"] == 1.0 and row["requests_logged"] > 0
    assert row["replay_paper_<="] == row["requests_logged"]
    out = run_study(tmp_path / "t", sweep, TriggerStudySettings(episodes=24, sequences=4))
    for name in ("trigger.csv", "trigger_runs.csv", "trigger.md", "trigger.png"):
        assert (out / name).is_file()
    assert "| 1.0 | 1 |" in (out / "trigger.md").read_text()


def test_a_log_that_disagrees_with_the_rewards_is_refused(sweep, tmp_path):
    import shutil

    copy = tmp_path / "sweep"
    shutil.copytree(sweep, copy)
    path = copy / "runs" / "latr_ir1.0" / "seed0" / "episodes.csv"
    with path.open(newline="") as f:
        rows = list(csv.DictReader(f))
    rows[-1]["requested"] = str(1 - int(float(rows[-1]["requested"] or 0)))
    with path.open("w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    with pytest.raises(ValueError, match="replaying its trigger"):
        measured_rows(copy)


def test_not_a_sweep(tmp_path):
    with pytest.raises(FileNotFoundError, match="not a sweep"):
        run_study(tmp_path / "t", tmp_path, TriggerStudySettings(sequences=2))
