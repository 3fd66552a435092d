"""A short seeded learning run: LATR with ir = 10 beats plain DQN on the sparse pendulum."""

import math
from dataclasses import replace

import numpy as np
import pytest

from latr.experiments.runner import DQNSettings, TrainSpec, run_training
from latr.learners.sb3 import LATRConfig
from latr.teachers.recorded import default_pendulum_teacher

SEEDS = (0, 1, 2)
EPISODES = 45
DQN = replace(DQNSettings(), learning_starts=200)


def _success(tmp_path, latr, seed):
    spec = TrainSpec(
        env_id="latr/SparseCartPole-v0",
        latr=latr,
        seed=seed,
        episodes=EPISODES,
        dqn=DQN,
        tensorboard=False,
        save_agent=False,
    )
    teacher = default_pendulum_teacher() if latr else None
    out = tmp_path / f"{'latr' if latr else 'dqn'}{seed}"
    run_training(spec, out, teacher)
    from latr.experiments.runner import read_episodes

    return float(np.nanmean(read_episodes(out)["success"][-15:]))


@pytest.mark.slow
def test_latr_ir10_learns_faster_than_dqn(tmp_path):
    latr = [_success(tmp_path, LATRConfig(improve_threshold=10.0, seed=s), s) for s in SEEDS]
    dqn = [_success(tmp_path, None, s) for s in SEEDS]
    # the last 15 of 45 episodes: LATR has had teachings since episode 15, DQN has not learned
    assert np.mean(latr) >= np.mean(dqn) + 0.25, (latr, dqn)
    assert min(latr) > max(dqn) or math.isclose(max(dqn), 0.0), (latr, dqn)
