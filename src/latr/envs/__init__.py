"""Gymnasium environments of the paper, registered on import.

``import latr.envs`` registers:

| id                          | class                                      | paper   |
|-----------------------------|--------------------------------------------|---------|
| ``latr/SparseCartPole-v0``  | :class:`latr.envs.pendulum.SparseCartPoleEnv` | IV-A |
"""

from __future__ import annotations

import gymnasium as gym

from latr.envs.pendulum import MAX_FRAMES, SUCCESS_FRAMES, SparseCartPoleEnv

ENV_ID = "latr/SparseCartPole-v0"
"""Gymnasium id of the sparse-reward inverted pendulum (paper IV-A)."""


def register_envs() -> None:
    """Register the project's environments with Gymnasium; calling it twice is harmless."""
    if ENV_ID not in gym.registry:
        # No max_episode_steps: the env truncates itself at frame 200, so that its final reward
        # can depend on the frame count; a TimeLimit wrapper would hide that from it.
        gym.register(
            id=ENV_ID,
            entry_point="latr.envs.pendulum:SparseCartPoleEnv",
            max_episode_steps=None,
        )


register_envs()

__all__ = ["ENV_ID", "MAX_FRAMES", "SUCCESS_FRAMES", "SparseCartPoleEnv", "register_envs"]
