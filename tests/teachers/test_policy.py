"""Tests of the teacher that runs a policy in its own environment."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from stable_baselines3 import DQN

from latr.core.teacher import Teacher, TeachingError, check_teacher
from latr.envs import ENV_ID, SparseCartPoleEnv
from latr.teachers.policy import PolicyTeacher


def balance(obs: np.ndarray) -> int:
    """A hand-tuned PD balancer that keeps the pole up for 200 frames."""
    return int(obs[2] + 0.5 * obs[3] + 0.05 * obs[0] + 0.1 * obs[1] > 0)


def test_good_policy_demonstrates_state_transitions() -> None:
    teacher = PolicyTeacher(balance, ENV_ID)
    assert isinstance(teacher, Teacher)
    demo = teacher.demonstrate(np.random.default_rng(0))
    assert demo is not None
    assert len(demo) == 200 and demo.episode_return == 1.0
    assert demo.truncated[-1] and not demo.terminated.any()
    np.testing.assert_array_equal(demo.next_obs[:-1], demo.obs[1:])
    assert demo.obs.dtype == np.float32 and demo.obs.shape == (200, 4)
    # the true actions are kept aside, and they are the policy's
    assert demo.hidden_actions is not None
    np.testing.assert_array_equal(demo.hidden_actions, [balance(o) for o in demo.obs])


def test_seeded_from_the_passed_generator() -> None:
    teacher = PolicyTeacher(balance, SparseCartPoleEnv())
    a = teacher.demonstrate(np.random.default_rng(5))
    b = teacher.demonstrate(np.random.default_rng(5))
    c = teacher.demonstrate(np.random.default_rng(6))
    assert a is not None and b is not None and c is not None
    np.testing.assert_array_equal(a.obs, b.obs)
    assert a.info["seed"] == b.info["seed"] != c.info["seed"]
    assert not np.array_equal(a.obs[0], c.obs[0])
    env = SparseCartPoleEnv()  # the seed in info reproduces the episode's start
    np.testing.assert_array_equal(env.reset(seed=int(a.info["seed"]))[0], a.obs[0])


def test_bad_policy_fails_teaching() -> None:
    teacher = PolicyTeacher(lambda obs: 0, ENV_ID)
    rng = np.random.default_rng(0)
    assert all(teacher.demonstrate(rng) is None for _ in range(5))
    keep_all = PolicyTeacher(lambda obs: 0, ENV_ID, success_only=False)
    demo = keep_all.demonstrate(rng)
    assert demo is not None and demo.rewards[-1] == -1.0 and demo.terminated[-1]
    assert len(demo) < 20


def test_success_only_needs_is_success() -> None:
    dense = gym.make("CartPole-v1", max_episode_steps=20)
    with pytest.raises(TeachingError, match="is_success"):
        PolicyTeacher(balance, dense).demonstrate(np.random.default_rng(0))
    demo = PolicyTeacher(balance, dense, success_only=False).demonstrate(np.random.default_rng(0))
    assert demo is not None and len(demo) == 20 and demo.truncated[-1]


def test_sb3_model_is_used_greedily() -> None:
    model = DQN("MlpPolicy", SparseCartPoleEnv(), learning_starts=0, seed=0, device="cpu")
    model.exploration_rate = 1.0  # a non-greedy predict would act at random
    teacher = PolicyTeacher(model, ENV_ID, success_only=False)
    demo = teacher.demonstrate(np.random.default_rng(0))
    assert demo is not None and demo.hidden_actions is not None
    greedy = model.predict(demo.obs, deterministic=True)[0]
    np.testing.assert_array_equal(demo.hidden_actions, greedy)


def test_space_mismatch_raises() -> None:
    teacher = PolicyTeacher(balance, ENV_ID)
    check_teacher(teacher, SparseCartPoleEnv())
    with pytest.raises(TeachingError, match="observation space"):
        check_teacher(teacher, gym.make("MountainCar-v0"))
    with pytest.raises(TeachingError, match="action space"):
        check_teacher(teacher, gym.make("CartPole-v1").observation_space, gym.spaces.Discrete(3))
    model = DQN("MlpPolicy", gym.make("MountainCar-v0"), device="cpu")
    with pytest.raises(TeachingError, match="observation_space"):
        PolicyTeacher(model, ENV_ID)


def test_bad_arguments_raise() -> None:
    with pytest.raises(TeachingError, match="callable"):
        PolicyTeacher(42, ENV_ID)  # type: ignore[arg-type]
    with pytest.raises(TeachingError, match=r"Gymnasium id or gym\.Env"):
        PolicyTeacher(balance, 3.0)  # type: ignore[arg-type]
