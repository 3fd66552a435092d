"""Tests of the sparse inverted pendulum (paper IV-A)."""

from __future__ import annotations

from collections.abc import Callable

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.error import ResetNeeded
from gymnasium.utils.env_checker import check_env
from gymnasium.wrappers import TimeLimit

import latr.envs
from latr.envs import ENV_ID, SparseCartPoleEnv

Policy = Callable[[np.ndarray], int]


def balance(obs: np.ndarray) -> int:
    """A hand-tuned PD balancer that keeps the pole up for 200 frames."""
    return int(obs[2] + 0.5 * obs[3] + 0.05 * obs[0] + 0.1 * obs[1] > 0)


def push_left(obs: np.ndarray) -> int:
    """Falls within ~10 frames."""
    return 0


def rollout(env: gym.Env, policy: Policy, seed: int) -> list[tuple]:
    obs, info = env.reset(seed=seed)
    assert info["frames"] == 0
    steps = []
    while True:
        action = policy(obs)
        obs2, reward, terminated, truncated, info = env.step(action)
        steps.append((obs, action, reward, terminated, truncated, info, obs2))
        obs = obs2
        if terminated or truncated:
            return steps


@pytest.mark.filterwarnings("ignore:.*infinity:UserWarning")
def test_check_env_passes() -> None:
    check_env(SparseCartPoleEnv(), skip_render_check=True)
    check_env(gym.make(ENV_ID).unwrapped, skip_render_check=True)


def test_registered_without_time_limit() -> None:
    assert ENV_ID in gym.registry
    assert gym.spec(ENV_ID).max_episode_steps is None
    env = gym.make(ENV_ID)
    wrapper: gym.Env = env
    while isinstance(wrapper, gym.Wrapper):
        assert not isinstance(wrapper, TimeLimit)
        wrapper = wrapper.env
    assert isinstance(env.unwrapped, SparseCartPoleEnv)
    latr.envs.register_envs()  # a second registration is a no-op, not an error


def test_make_passes_constructor_arguments() -> None:
    env = gym.make(ENV_ID, max_frames=50, success_frames=40)
    assert env.unwrapped.max_frames == 50  # type: ignore[attr-defined]
    steps = rollout(env, balance, seed=0)
    assert len(steps) == 50 and steps[-1][4] and steps[-1][2] == 1.0


@pytest.mark.parametrize("policy", [balance, push_left])
def test_seeded_rollouts_are_equal(policy: Policy) -> None:
    a = rollout(SparseCartPoleEnv(), policy, seed=7)
    b = rollout(SparseCartPoleEnv(), policy, seed=7)
    c = rollout(SparseCartPoleEnv(), policy, seed=8)
    assert len(a) == len(b)
    for sa, sb in zip(a, b, strict=True):
        np.testing.assert_array_equal(sa[0], sb[0])
        np.testing.assert_array_equal(sa[6], sb[6])
        assert sa[1:6] == sb[1:6]
    assert not np.array_equal(a[0][0], c[0][0])


def test_fast_failure_ends_with_minus_one() -> None:
    steps = rollout(SparseCartPoleEnv(), push_left, seed=0)
    assert len(steps) < 20
    *middle, last = steps
    assert all(s[2] == 0.0 and not s[3] and not s[4] for s in middle)
    assert last[2] == -1.0 and last[3] and not last[4]
    assert last[5]["is_success"] is False
    assert last[5]["frames"] == len(steps)
    assert last[5]["reward_failure"] == -1.0 and last[5]["reward_success"] == 0.0


def test_expert_run_of_200_frames_ends_with_plus_one() -> None:
    steps = rollout(SparseCartPoleEnv(), balance, seed=3)
    assert len(steps) == 200
    *middle, last = steps
    assert all(s[2] == 0.0 and not s[3] and not s[4] for s in middle)
    assert "is_success" not in middle[-1][5]
    assert last[2] == 1.0
    assert last[4] is True and last[3] is False  # truncated, not terminated
    assert last[5] == {
        "frames": 200,
        "reward_success": 1.0,
        "reward_failure": 0.0,
        "is_success": True,
    }


def test_threshold_is_inclusive() -> None:
    """A fall on frame n ends with +1 iff n >= success_frames (paper: "more than 195")."""
    n = len(rollout(SparseCartPoleEnv(), push_left, seed=0))  # frame on which the pole falls
    at = rollout(SparseCartPoleEnv(max_frames=200, success_frames=n), push_left, seed=0)
    above = rollout(SparseCartPoleEnv(max_frames=200, success_frames=n + 1), push_left, seed=0)
    assert len(at) == len(above) == n
    assert at[-1][3] and at[-1][2] == 1.0 and at[-1][5]["is_success"] is True
    assert above[-1][3] and above[-1][2] == -1.0 and above[-1][5]["is_success"] is False


def test_reward_terms_sum_to_reward_and_ends_are_exclusive() -> None:
    env = SparseCartPoleEnv()
    rng = np.random.default_rng(0)
    for seed in range(10):
        policy = balance if seed % 2 else (lambda _o: int(rng.integers(2)))
        for obs, _a, reward, terminated, truncated, info, _o2 in rollout(env, policy, seed):
            assert reward == info["reward_success"] + info["reward_failure"]
            assert not (terminated and truncated)
            assert env.observation_space.contains(obs)
            assert ("is_success" in info) == (terminated or truncated)


def test_step_after_end_or_before_reset_raises() -> None:
    env = SparseCartPoleEnv()
    with pytest.raises(ResetNeeded, match="reset"):
        env.step(0)
    rollout(env, push_left, seed=0)
    with pytest.raises(ResetNeeded, match="reset"):
        env.step(0)


@pytest.mark.parametrize(
    ("max_frames", "success_frames"), [(0, 1), (200, 0), (200, 201), (10.5, 5)]
)
def test_bad_arguments_name_the_valid_range(max_frames: int, success_frames: int) -> None:
    with pytest.raises(ValueError, match="must be"):
        SparseCartPoleEnv(max_frames=max_frames, success_frames=success_frames)
