"""Algorithm 1 without any RL library: LATRConfig's parts and LATRLoop over a scripted learner."""

import json
import math

import gymnasium as gym
import numpy as np
import pytest

from latr.core.demo_buffer import DemoTransitions
from latr.core.loop import (
    LATRConfig,
    LATRError,
    LATRLoop,
    ReplayTransitions,
    run_episode,
)
from latr.core.schedule import DemoSchedule
from latr.core.teacher import Demonstration
from latr.core.trigger import TeachingTrigger

OBS = gym.spaces.Box(-1.0, 1.0, (2,), dtype=np.float32)
ACT = gym.spaces.Discrete(2)


def test_config_is_made_of_its_parts_and_names_route_to_them():
    cfg = LATRConfig(improve_threshold=10.0, n_demo_ini=3.0)
    assert cfg == LATRConfig(
        trigger=TeachingTrigger(improve_threshold=10.0), schedule=DemoSchedule(n_demo_ini=3.0)
    )
    assert cfg.trigger.window == 5 and cfg.schedule.decay_ratio == 2.0
    # a name changes that value of the part given with it
    both = LATRConfig(trigger=TeachingTrigger(window=2), interval=3)
    assert (both.trigger.window, both.trigger.interval) == (2, 3)
    moved = cfg.with_params(window=1, decay_ratio=0.5, seed=7)
    assert (moved.trigger.window, moved.trigger.improve_threshold) == (1, 10.0)
    assert (moved.schedule.n_demo_ini, moved.schedule.decay_ratio, moved.seed) == (3.0, 0.5, 7)
    with pytest.raises(LATRError, match=r"unknown LATR parameter.*colour.*valid: .*window"):
        cfg.with_params(colour="red")
    with pytest.raises(ValueError, match="window k must be an integer >= 1"):
        cfg.with_params(window=0)
    with pytest.raises(LATRError, match="trigger must be a TeachingTrigger"):
        LATRConfig(trigger=5)  # type: ignore[arg-type]


def test_config_files_keep_their_flat_layout_and_old_files_read():
    cfg = LATRConfig(improve_threshold=math.inf, strict=True, max_requests=3)
    d = cfg.to_dict()
    assert list(d)[:10] == [
        *("window", "improve_threshold", "interval", "rule", "n_demo_ini", "decay_ratio"),
        *("demo_capacity", "estimator", "seed", "strict"),
    ]
    assert d["improve_threshold"] == "inf" and d["strict"] is True and d["max_requests"] == 3
    assert LATRConfig.from_dict(json.loads(json.dumps(d))) == cfg
    old = {k: v for k, v in LATRConfig().to_dict().items() if k != "max_teaching_seconds"}
    assert LATRConfig.from_dict(old) == LATRConfig()  # a key a file predates reads as default


class ScriptedLearner:
    """An off-policy learner without networks: acts by a script, counts its updates."""

    def __init__(self):
        self.replay: list[tuple[np.ndarray, int, np.ndarray]] = []
        self.updates: list[tuple[int, str]] = []
        self.logged: dict[str, float] = {}

    def act(self, obs):
        return len(self.replay) % 2

    def store(self, obs, action, reward, next_obs, terminated, truncated):
        self.replay.append((obs, action, next_obs))

    def update(self, n, sample=None):
        if sample is not None:
            batch = sample(4)
            assert isinstance(batch, DemoTransitions) and batch.actions.shape == (4, 1)
        self.updates.append((n, "demo" if sample else "replay"))

    def replay_transitions(self):
        obs, act, nxt = zip(*self.replay, strict=True)
        return ReplayTransitions(np.array(obs), np.array(nxt), np.array(act).reshape(-1, 1))

    def buffer_actions(self, actions):
        return actions

    def log_value(self, key, value):
        self.logged[key] = value


class Walk(gym.Env):
    """Five frames of a drifting point; reward -1 at the end (never improves)."""

    observation_space, action_space = OBS, ACT

    def reset(self, seed=None, options=None):
        super().reset(seed=seed)
        self.t, self.x = 0, np.zeros(2, np.float32)
        return self.x.copy(), {}

    def step(self, action):
        self.t += 1
        self.x = np.clip(self.x + (0.1 if action else -0.1), -1, 1).astype(np.float32)
        return self.x.copy(), -1.0 if self.t == 5 else 0.0, False, self.t == 5, {}


class Teacher:
    observation_space, action_space = OBS, ACT

    def demonstrate(self, rng):
        obs = rng.uniform(-1, 1, (3, 2)).astype(np.float32)
        zeros = np.zeros(3, np.float32)
        return Demonstration(obs, obs + 0.1, zeros, zeros, zeros, hidden_actions=np.ones(3))


def test_run_episode_is_algorithm_1_over_any_learner():
    cfg = LATRConfig(window=1, interval=2, improve_threshold=math.inf, n_demo_ini=3, decay_ratio=1)
    loop, learner = LATRLoop(cfg, OBS, ACT, Teacher(), seed=0), ScriptedLearner()
    records = [run_episode(loop, Walk(), learner) for _ in range(6)]
    # checks at e = 4, 6 (2k + 1 = 3 episodes needed): a teaching each, N_demo = 3, then 2
    assert [r.requested for r in records] == [False, False, False, True, False, True]
    assert [r.n_demo for r in records] == [0, 0, 0, 3, 2, 3]
    # every frame: one replay update, then N_demo demonstration updates (line 15)
    per_frame = learner.updates[3 * 5 * 1 :]
    assert per_frame[:2] == [(1, "replay"), (3, "demo")]
    assert [r.demo_updates for r in records] == [0, 0, 0, 15, 10, 15]
    assert [r.timesteps for r in records] == [5, 10, 15, 20, 25, 30]
    assert records[-1].demo_transitions == 6 and loop.n_taught == 2
    assert 0.0 <= records[-1].demo_accuracy <= 1.0  # scored against the hidden actions
    assert learner.logged["teaching/requests"] == 2
    assert loop.episode == 7 and loop.started  # episode 7's lines 4-8 already ran


def test_without_a_teacher_nothing_is_stored_or_updated_from_demonstrations():
    loop, learner = LATRLoop(LATRConfig(), OBS, ACT, None, seed=0), ScriptedLearner()
    for _ in range(12):
        run_episode(loop, Walk(), learner)
    assert {kind for _, kind in learner.updates} == {"replay"}
    assert loop.n_requests == 0 and len(loop.demo_buffer) == 0
