"""A person teaching from the terminal (``latr train --teacher console``).

When LATR asks, the terminal shows (and, with a :class:`~latr.teachers.speech.Speaker`, says)
the request; the person presses Enter to start (or types ``s`` to skip: a failed teaching),
then drives the environment with keys at a human pace, one frame per ``frame_seconds``: for an
action space of two actions ``a``/``d`` or the left/right arrows, for up to ten actions the
digits ``0``-``9``; a frame without a key repeats the last action; ``q`` ends the teaching early.
At the end the person answers whether the teaching succeeded (paper IV-B-2: "an interface to
input whether the teaching was successful"); a rejected teaching is not stored.

The learner receives the states only: the keys go to ``Demonstration.hidden_actions`` (to score
the action estimator), never to learning. The teaching runs in the teacher's own environment,
made from the learner's id.
"""

from __future__ import annotations

import contextlib
import os
import select
import sys
import time
from collections.abc import Iterator
from dataclasses import dataclass
from typing import IO, Any

import gymnasium as gym
import numpy as np

from latr.core.teacher import Demonstration, TeachingError
from latr.teachers.speech import Speaker

ARROWS = {"\x1b[D": "a", "\x1b[C": "d"}
"""Escape sequences of the left and right arrows, as the keys they stand for."""
MAX_ACTIONS = 10
"""The most actions the digits can drive."""


@dataclass(frozen=True)
class ConsoleConfig:
    """How the terminal teaching runs."""

    frame_seconds: float = 0.1
    """Wall time of one frame [s]: the simulation at a human pace (10 frames a second)."""
    max_frames: int = 1000
    """Longest teaching [frames] (the environment's own limit ends it earlier)."""
    request: str = "Help!"
    """What the robot asks."""

    def __post_init__(self) -> None:
        if not 0 < self.frame_seconds <= 5:
            raise TeachingError(
                f"ConsoleConfig.frame_seconds must lie in (0, 5] s, got {self.frame_seconds!r}"
            )
        if not (isinstance(self.max_frames, int) and self.max_frames >= 1):
            raise TeachingError(
                f"ConsoleConfig.max_frames must be an int >= 1, got {self.max_frames!r}"
            )


def key_actions(n: int) -> dict[str, int]:
    """The keys that choose each of ``n`` discrete actions."""
    keys = {str(i): i for i in range(n)}
    if n == 2:
        keys.update({"a": 0, "d": 1})
    return keys


def parse_keys(text: str) -> list[str]:
    """The keys in a chunk of terminal input (arrow escape sequences as ``a``/``d``)."""
    out: list[str] = []
    i = 0
    while i < len(text):
        seq = text[i : i + 3]
        if seq in ARROWS:
            out.append(ARROWS[seq])
            i += 3
            continue
        out.append(text[i])
        i += 1
    return out


class ConsoleTeacher:
    """Teachings by a person at the terminal (module docstring).

    Args:
        env_id: the learner's environment id (the teacher makes its own environment).
        config: the pacing and the request (default :class:`ConsoleConfig`).
        speaker: says the request aloud (None: shown only).
        stdin: the terminal's input (default ``sys.stdin``); must be a terminal.
        stdout: where prompts go (default ``sys.stdout``).

    Raises:
        TeachingError: an action space the keys cannot drive, or an input that is not a
            terminal.
    """

    def __init__(
        self,
        env_id: str,
        config: ConsoleConfig | None = None,
        speaker: Speaker | None = None,
        stdin: IO[str] | None = None,
        stdout: IO[str] | None = None,
    ) -> None:
        import latr.envs  # noqa: F401  (registers the project's ids)

        self.config = config if config is not None else ConsoleConfig()
        self.env = gym.make(env_id)
        space = self.env.action_space
        if not isinstance(space, gym.spaces.Discrete) or int(space.n) > MAX_ACTIONS:
            raise TeachingError(
                f"the console teacher drives discrete actions with at most {MAX_ACTIONS} "
                f"choices by keys; {env_id} has {space}"
            )
        self.observation_space: gym.Space[Any] = self.env.observation_space
        self.action_space: gym.Space[Any] = space
        self.keys = key_actions(int(space.n))
        self.speaker = speaker
        self.stdin = stdin if stdin is not None else sys.stdin
        self.stdout = stdout if stdout is not None else sys.stdout
        if not self.stdin.isatty():
            raise TeachingError(
                "the console teacher needs a terminal to read keys from (stdin is not a tty); "
                "run latr train in a terminal, or choose another --teacher"
            )
        self.log: list[dict[str, Any]] = []

    # ---- terminal -----------------------------------------------------------------------
    def _say(self, text: str) -> None:
        self.stdout.write(text.replace("\n", "\r\n") + "\r\n")
        self.stdout.flush()

    def _line(self) -> str:
        line = self.stdin.readline()
        if line == "":
            raise TeachingError("the terminal closed during a teaching")
        return line.strip().lower()

    @contextlib.contextmanager
    def _keys_mode(self) -> Iterator[None]:
        """Keys without Enter and without echo (cbreak), restored afterwards."""
        import termios
        import tty

        fd = self.stdin.fileno()
        old = termios.tcgetattr(fd)
        try:
            tty.setcbreak(fd)
            yield
        finally:
            termios.tcsetattr(fd, termios.TCSADRAIN, old)

    def _read_keys(self, until: float) -> list[str]:
        """The keys typed before the wall time ``until``."""
        fd = self.stdin.fileno()
        chunks = []
        while True:
            left = until - time.monotonic()
            if left <= 0:
                break
            ready, _, _ = select.select([fd], [], [], left)
            if not ready:
                break
            data = os.read(fd, 64)
            if not data:
                break
            chunks.append(data.decode(errors="ignore"))
        return parse_keys("".join(chunks))

    # ---- the teaching -------------------------------------------------------------------
    def demonstrate(self, rng: np.random.Generator) -> Demonstration | None:
        """One teaching from the terminal; None if skipped or rejected (nothing stored)."""
        c = self.config
        if self.speaker is not None:  # shows (and says) its own text
            self.speaker.say()
        else:
            self._say(f"robot: {c.request}")
        keys = ", ".join(sorted(self.keys))
        self._say(
            f"Teach with the keys {keys} (one frame every {c.frame_seconds:g} s; no key: the "
            "last action again; q: stop). Press Enter to start, or type s and Enter to skip."
        )
        started = time.monotonic()
        if self._line().startswith("s"):
            self._say("skipped: nothing is stored")
            self.log.append({"outcome": "skipped", "frames": 0, "seconds": 0.0})
            return None
        seed = int(rng.integers(2**31 - 1))
        obs, _ = self.env.reset(seed=seed)
        states, rewards, terms, truncs, actions = [obs], [], [], [], []
        action = 0
        stopped = False
        with self._keys_mode():
            deadline = time.monotonic()
            for k in range(c.max_frames):
                deadline += c.frame_seconds
                for key in self._read_keys(deadline):
                    if key == "q":
                        stopped = True
                    elif key in self.keys:
                        action = self.keys[key]
                obs, reward, term, trunc, _ = self.env.step(action)
                states.append(obs)
                rewards.append(float(reward))
                terms.append(bool(term))
                truncs.append(bool(trunc) or stopped or k == c.max_frames - 1)
                actions.append(action)
                if k % 10 == 0:
                    self._say(f"frame {k + 1}: action {action}, reward so far {sum(rewards):g}")
                if term or truncs[-1]:
                    break
        ret = sum(rewards)
        self._say(f"the teaching took {len(rewards)} frames, reward {ret:g}.")
        answer = ""
        while answer not in ("y", "n"):
            self._say("Was the teaching successful? [y/n]")
            answer = self._line()[:1]
        seconds = time.monotonic() - started
        outcome = "stored" if answer == "y" else "rejected"
        self.log.append({"outcome": outcome, "frames": len(rewards), "seconds": seconds})
        if answer != "y":
            self._say("rejected: nothing is stored")
            return None
        self._say("stored")
        return Demonstration(
            obs=np.asarray(states[:-1]),
            next_obs=np.asarray(states[1:]),
            rewards=np.asarray(rewards, dtype=np.float32),
            terminated=np.asarray(terms),
            truncated=np.asarray(truncs),
            hidden_actions=np.asarray(actions, dtype=np.int64),
            source="console",
            info={"seed": float(seed)},
        )

    def describe(self) -> dict[str, Any]:
        """The pacing and the log of the teachings."""
        return {
            "frame_seconds": self.config.frame_seconds,
            "keys": dict(self.keys),
            "teachings": list(self.log),
        }


__all__ = ["ConsoleConfig", "ConsoleTeacher", "key_actions", "parse_keys"]
