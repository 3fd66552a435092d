"""The teacher protocol (paper III-B, IV-B-2): a teacher returns a demonstration or nothing.

A demonstration is a sequence of *state transitions* observed while the teacher acted: the
learner sees states, rewards and episode ends, never the teacher's actions (paper III-E). Those
are estimated later by the action estimator (Algorithm 4). ``None`` stands for the paper's
"teaching failed" input: such a teaching is not stored.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol, runtime_checkable

import gymnasium as gym
import numpy as np


class TeachingError(ValueError):
    """A teacher or demonstration that cannot be used (wrong spaces, corrupt file, ...)."""


@dataclass(frozen=True)
class Demonstration:
    """State transitions observed during one teaching.

    Attributes:
        obs: states s_t, ``[T, *obs_shape]``.
        next_obs: states s_{t+1}, ``[T, *obs_shape]``.
        rewards: rewards r_t, ``[T]``.
        terminated: whether s_{t+1} is terminal (no bootstrapping), ``[T]``.
        truncated: whether the episode was cut after s_{t+1} (time limit), ``[T]``.
        hidden_actions: the teacher's true actions where the source knows them, ``[T, ...]``.
            Kept only to *evaluate* the action estimator; LATR never reads them for learning.
        source: a short description of where it came from (for the teaching log).
    """

    obs: np.ndarray
    next_obs: np.ndarray
    rewards: np.ndarray
    terminated: np.ndarray
    truncated: np.ndarray
    hidden_actions: np.ndarray | None = None
    source: str = ""
    info: dict[str, float] = field(default_factory=dict)

    def __post_init__(self) -> None:
        n = len(self.obs)
        if n == 0:
            raise TeachingError("a demonstration needs at least one transition")
        for name in ("next_obs", "rewards", "terminated", "truncated"):
            if len(getattr(self, name)) != n:
                raise TeachingError(
                    f"demonstration field {name!r} has {len(getattr(self, name))} rows, obs has {n}"
                )
        if self.obs.shape != self.next_obs.shape:
            raise TeachingError(
                f"obs {self.obs.shape} and next_obs {self.next_obs.shape} differ in shape"
            )
        if self.hidden_actions is not None and len(self.hidden_actions) != n:
            raise TeachingError("hidden_actions must have one row per transition")
        if not (np.all(np.isfinite(self.obs)) and np.all(np.isfinite(self.next_obs))):
            raise TeachingError("demonstration states contain NaN or inf")

    def __len__(self) -> int:
        return len(self.obs)

    @property
    def episode_return(self) -> float:
        """Sum of the demonstration's rewards."""
        return float(np.sum(self.rewards))

    def check_space(self, observation_space: gym.Space) -> None:
        """Raise :class:`TeachingError` unless the states fit ``observation_space``."""
        shape = getattr(observation_space, "shape", None)
        if shape is None or tuple(self.obs.shape[1:]) != tuple(shape):
            raise TeachingError(
                f"demonstration states have shape {self.obs.shape[1:]}, the environment's "
                f"observation space is {observation_space}"
            )


@runtime_checkable
class Teacher(Protocol):
    """Anything that can be asked for one teaching.

    ``demonstrate`` returns a :class:`Demonstration`, or ``None`` when the teaching failed (the
    paper's interface input "teaching was not successful": nothing is stored).
    """

    observation_space: gym.Space
    action_space: gym.Space

    def demonstrate(self, rng: np.random.Generator) -> Demonstration | None:
        """Give one teaching; ``rng`` is the learner's generator for any random choice."""
        ...


def check_teacher(
    teacher: Teacher, env: gym.Env | gym.Space, action_space: gym.Space | None = None
) -> None:
    """Raise :class:`TeachingError` unless ``teacher``'s spaces match the learner's.

    Args:
        teacher: the teacher to check.
        env: the learner's environment, or its observation space (then pass ``action_space``).
        action_space: the learner's action space when ``env`` is a space.
    """
    if isinstance(env, gym.Space):
        obs_space, act_space = env, action_space
    else:
        obs_space, act_space = env.observation_space, env.action_space
    if teacher.observation_space != obs_space:
        raise TeachingError(
            f"teacher's observation space {teacher.observation_space} does not match the "
            f"environment's {obs_space}"
        )
    if act_space is not None and teacher.action_space != act_space:
        raise TeachingError(
            f"teacher's action space {teacher.action_space} does not match the "
            f"environment's {act_space}"
        )
