"""Helpers shared by the tests of the tool environments (hacksaw, kanna)."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import gymnasium as gym
import pytest
from gymnasium.utils.env_checker import check_env

KEEP = 12
"""Action (0, 0): keep both targets."""

Ends = list[tuple[float, bool, bool]]


def check_registered(env_id: str, cls: type, short_config: Any) -> Ends:
    """``env_id`` makes a ``cls`` that passes ``check_env`` and ends its strokes itself.

    Args:
        env_id: the registered id.
        cls: the environment class.
        short_config: a config of 3 frames (its ``stroke_end_terminal`` says how the third
            ends).

    Returns:
        ``(reward, terminated, truncated)`` of each frame of a 3-frame episode of ``KEEP``.
    """
    made = gym.make(env_id)
    assert isinstance(made.unwrapped, cls)
    assert gym.spec(env_id).max_episode_steps is None  # the env ends its strokes itself
    check_env(made.unwrapped, skip_render_check=True)
    short = gym.make(env_id, config=short_config)
    short.reset(seed=0)
    ends = [short.step(KEEP)[1:4] for _ in range(3)]
    last = (True, False) if short_config.stroke_end_terminal else (False, True)
    assert [e[1:] for e in ends] == [(False, False), (False, False), last]
    assert short.unwrapped.max_episode_steps == 3  # type: ignore[attr-defined]
    return ends


@pytest.fixture
def registered() -> Callable[[str, type, Any], Ends]:
    """:func:`check_registered`."""
    return check_registered
