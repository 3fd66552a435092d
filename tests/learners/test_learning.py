"""A short seeded learning run: LATR with ir = 10 beats plain DQN on the sparse pendulum."""

from dataclasses import replace

import numpy as np
import pytest

from latr.experiments.runner import DQNSettings, TrainSpec, read_episodes, run_training
from latr.learners.sb3 import LATRConfig
from latr.teachers.recorded import default_pendulum_teacher

SEEDS = range(6)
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
    return float(np.nanmean(read_episodes(out)["success"][-15:]))


@pytest.mark.slow
def test_latr_ir10_learns_faster_than_dqn(tmp_path):
    # Teaching starts at episode 15 (2k + 1 = 11 rewards, e mod 5 = 0); DQN's sparse reward
    # rarely propagates within 45 episodes. Success over the last 15 episodes, 6 seeds.
    latr = [_success(tmp_path, LATRConfig(improve_threshold=10.0, seed=s), s) for s in SEEDS]
    dqn = [_success(tmp_path, None, s) for s in SEEDS]
    assert np.mean(latr) >= np.mean(dqn) + 0.1, (latr, dqn)
    assert sum(a > b for a, b in zip(latr, dqn, strict=True)) >= len(SEEDS) // 2, (latr, dqn)
