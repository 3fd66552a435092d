"""A person teaching from the terminal (``latr train --teacher console``).

When LATR asks, the terminal shows (and, with a :class:`~latr.teachers.speech.Speaker`, says)
the request; the person presses Enter to start (or types ``s`` to skip: a failed teaching),
then drives the environment with keys at a human pace, one frame per ``frame_seconds``: for an
action space of two actions ``a``/``d`` or the left/right arrows, for up to ten actions the
digits ``0``-``9``; a frame without a key repeats the last action; ``q`` ends the teaching early.

On the humanoid's tools (an environment with ``run_teaching``: the hacksaw, the kanna) the keys
do not choose actions: the person pushes on the robot's forearms while the controller runs on
``F_def`` (the kinesthetic path of paper IV-B-2: the wrist sensors measure the resultant). The
up/down arrows change the push on the right forearm, ``w``/``s`` on the left, by
``push_step`` a press (down positive, within ``push_limits``); ``q`` lets go and the stroke
plays out. The learner's hidden actions are the realised press changes
(:func:`latr.teachers.kinesthetic.hidden_actions`).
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

ARROWS = {"\x1b[D": "a", "\x1b[C": "d", "\x1b[A": "up", "\x1b[B": "down"}
"""Escape sequences of the arrows, as the keys they stand for."""
NUDGES = {"up": (0, 1.0), "down": (0, -1.0), "w": (1, 1.0), "s": (1, -1.0)}
"""Tool teaching: key -> (hand: 0 right, 1 left; sign of the push change)."""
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
    push_step: float = 5.0
    """Tool teaching: change of a forearm's push per key press [N]."""
    push_limits: tuple[float, float] = (-60.0, 140.0)
    """Tool teaching: range of each forearm's push [N] (down positive; negative lifts)."""

    def __post_init__(self) -> None:
        check_pacing(self)


def check_pacing(config: Any) -> None:
    """Check the fields a person's teaching configs share.

    ``frame_seconds``, ``max_frames``, ``push_step`` and ``push_limits`` of a
    :class:`ConsoleConfig` or a ``WebConfig``.

    Raises:
        TeachingError: naming the config, the field and its valid range.
    """
    name = type(config).__name__
    lo, hi = config.push_limits
    if not (config.push_step > 0 and lo <= 0 <= hi):
        raise TeachingError(
            f"{name}.push_step must be > 0 N and push_limits (low, high) around 0 N, got "
            f"{config.push_step!r}, {config.push_limits!r}"
        )
    if not 0 < config.frame_seconds <= 5:
        raise TeachingError(
            f"{name}.frame_seconds must lie in (0, 5] s, got {config.frame_seconds!r}"
        )
    if not (isinstance(config.max_frames, int) and config.max_frames >= 1):
        raise TeachingError(f"{name}.max_frames must be an int >= 1, got {config.max_frames!r}")


def teaching_summary(run: Any) -> str:
    """A tool teaching in words: its reward, the cut it made (hacksaw) and whether it fell."""
    stroke = run.infos[-1].get("stroke", {}) if run.infos else {}
    words = [f"reward {float(np.sum(run.rewards)):g}"]
    if "depth_gain" in stroke:
        words.append(f"cut {1e3 * float(stroke['depth_gain']):.2f} mm")
    if stroke.get("fell"):
        words.append("the robot fell")
    return ", ".join(words)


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
        self.tool = hasattr(self.env.unwrapped, "run_teaching")  # teach by pushing the arms
        if not self.tool and (
            not isinstance(space, gym.spaces.Discrete) or int(space.n) > MAX_ACTIONS
        ):
            raise TeachingError(
                f"the console teacher drives discrete actions with at most {MAX_ACTIONS} "
                f"choices by keys; {env_id} has {space}"
            )
        self.observation_space: gym.Space[Any] = self.env.observation_space
        self.action_space: gym.Space[Any] = space
        self.keys = (
            dict.fromkeys(NUDGES, 0) if self.tool else key_actions(int(space.n))  # type: ignore[attr-defined]
        )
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
        while True:  # what is typed already is read even when the frame is late
            left = max(until - time.monotonic(), 0.0)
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
        if self.tool:
            self._say(
                f"Push on the robot's forearms: up/down arrows the right one, w/s the left one, "
                f"{c.push_step:g} N a press (one frame every {c.frame_seconds:g} s; q: let go). "
                "Press Enter to start, or type s and Enter to skip."
            )
        else:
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
        if self.tool:
            return self._teach_tool(seed, started)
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
        if not self._accepted(started, len(rewards)):
            return None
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

    def _accepted(self, started: float, frames: int) -> bool:
        """Ask whether the teaching succeeded, and log it (a rejected one stores nothing)."""
        answer = ""
        while answer not in ("y", "n"):
            self._say("Was the teaching successful? [y/n]")
            answer = self._line()[:1]
        outcome = "stored" if answer == "y" else "rejected"
        seconds = time.monotonic() - started
        self.log.append({"outcome": outcome, "frames": frames, "seconds": seconds})
        self._say("stored" if answer == "y" else "rejected: nothing is stored")
        return answer == "y"

    def _teach_tool(self, seed: int, started: float) -> Demonstration | None:
        """A teaching by pushing on the forearms (module docstring)."""
        from latr.teachers.kinesthetic import PRESS_FEATURES, state_only_demonstration

        c, env = self.config, self.env.unwrapped
        push = np.zeros(2)  # down on the (right, left) forearm [N]
        let_go = False
        deadline = time.monotonic()

        def person(k: int, state: np.ndarray) -> np.ndarray:
            nonlocal deadline, let_go
            now = time.monotonic()  # the pace starts with the stroke, and a slow frame waits
            deadline = max(deadline + c.frame_seconds, now) if k else now + c.frame_seconds
            for key in self._read_keys(deadline):
                if key == "q":
                    let_go = True
                elif key in NUDGES and not let_go:
                    hand, sign = NUDGES[key]
                    push[hand] = np.clip(push[hand] + sign * c.push_step, *c.push_limits)
            if let_go:
                push[:] = 0.0
            if k % 10 == 0:
                p = np.asarray(state, dtype=float)[list(PRESS_FEATURES)]
                self._say(
                    f"frame {k + 1}: push right {push[0]:g} N, left {push[1]:g} N; wrist press "
                    f"right {p[0]:.1f} N, left {p[1]:.1f} N"
                )
            out = np.zeros((2, 3))
            out[:, 2] = -push
            return out

        with self._keys_mode():
            run = env.run_teaching(person, seed=seed)  # type: ignore[attr-defined]
        self._say(f"the teaching took {len(run.rewards)} frames: {teaching_summary(run)}.")
        if not self._accepted(started, len(run.rewards)):
            return None
        press = run.states[:, list(PRESS_FEATURES)].astype(float)
        config = env.config  # type: ignore[attr-defined]
        return state_only_demonstration(run, press, config, "console", {"seed": float(seed)})

    def describe(self) -> dict[str, Any]:
        """The pacing and the log of the teachings."""
        return {
            "frame_seconds": self.config.frame_seconds,
            "keys": dict(self.keys),
            "teachings": list(self.log),
        }


__all__ = [
    "ConsoleConfig",
    "ConsoleTeacher",
    "check_pacing",
    "key_actions",
    "parse_keys",
    "teaching_summary",
]
