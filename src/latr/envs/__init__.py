"""Gymnasium environments of the paper, registered on import.

``import latr.envs`` registers:

| id                          | class                                      | paper   |
|-----------------------------|--------------------------------------------|---------|
| ``latr/SparseCartPole-v0``  | :class:`latr.envs.pendulum.SparseCartPoleEnv` | IV-A |
| ``latr/Hacksaw-v0``         | :class:`latr.envs.tools.hacksaw.HacksawEnv`   | IV-B |
| ``latr/Kanna-v0``           | :class:`latr.envs.tools.kanna.KannaEnv`       | IV-C |

The tool tasks are imported only when they are made (``gym.make``): importing ``latr.envs`` does
not load MuJoCo.
"""

from __future__ import annotations

import gymnasium as gym

from latr.envs.pendulum import MAX_FRAMES, SUCCESS_FRAMES, SparseCartPoleEnv

ENV_ID = "latr/SparseCartPole-v0"
"""Gymnasium id of the sparse-reward inverted pendulum (paper IV-A)."""

HACKSAW_ID = "latr/Hacksaw-v0"
"""Gymnasium id of the hacksaw task (paper IV-B); ``gym.make(HACKSAW_ID, config=...)``."""

KANNA_ID = "latr/Kanna-v0"
"""Gymnasium id of the Japanese planer task (paper IV-C); ``gym.make(KANNA_ID, config=...)``."""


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
    if HACKSAW_ID not in gym.registry:
        # No TimeLimit either: the env ends each stroke itself after its 80 frames.
        gym.register(
            id=HACKSAW_ID,
            entry_point="latr.envs.tools.hacksaw:HacksawEnv",
            max_episode_steps=None,
        )
    if KANNA_ID not in gym.registry:
        # No TimeLimit: the env ends each stroke itself and gives its verdict on the last frame.
        gym.register(
            id=KANNA_ID,
            entry_point="latr.envs.tools.kanna:KannaEnv",
            max_episode_steps=None,
        )


register_envs()

__all__ = [
    "ENV_ID",
    "HACKSAW_ID",
    "KANNA_ID",
    "MAX_FRAMES",
    "SUCCESS_FRAMES",
    "SparseCartPoleEnv",
    "register_envs",
]
