"""Scripted hacksaw strokes: the sound classifier's data set (paper IV-B-1).

"To collect a data set for pre-training, a microphone was placed beside the wood and the expert
actually cut the wood with a hacksaw [...] the expert not only operated the hacksaw well to
collect positive examples but also intentionally operated the hacksaw poorly to collect
negative examples." Here the strokes are full episodes of :class:`~latr.envs.tools.hacksaw.
HacksawEnv` (robot, controller, cutting model, a new randomised synthesiser per stroke) whose
press targets follow a scripted profile (:meth:`HacksawEnv.step_target`) instead of a learner.

Kinds (:data:`KINDS`), each stroke drawing its own level, hand balance and slow wander:

=========  =====  ==================================================================
kind       label  press per hand
=========  =====  ==================================================================
expert     1      11-13 N, hands within 5 %, ±5 % wander (1 Hz): the best constant
                  press of the sweep below, with a person's small variations
light      0      1-3 N, ±10 % wander: the teeth barely bite and skate
hard       0      16.5-18 N, ±3 % wander: clogged gullets, binding and stick-slip; from
                  18.5 N a stuck saw pushes the robot over at the start of the stroke
uneven     0      8-12 N on average, the hands 60-80 % apart (e.g. 2 / 18 N), the heavy
                  side changing during the stroke (a see-saw at ~1.5 Hz) and the total
                  wandering by ±50 % (3 Hz)
=========  =====  ==================================================================

Measured (12 strokes of each kind, seed 1, default configuration; mean ± std of the depth of
cut and of the oracle-good frames of 80): expert 946 ± 14 um, 56.1 ± 2.5 frames; light
150 ± 64 um, 1.2 ± 1.1; hard 922 ± 16 um, 9.6 ± 3.9; uneven 775 ± 87 um, 32.8 ± 9.3 (17-48);
no falls.

The expert level comes from a sweep over constant presses (:func:`press_sweep`, one stroke per
press, uncut wood, default configuration; depth of cut / oracle-good frames of 80):

======  ===  ===  ===  ===  ===  ===  ===  ===  ===  ===  ===  ===  ====  =========
N/hand  2    4    6    8    10   11   12   13   14   16   17   18   18.5  20 / 30
======  ===  ===  ===  ===  ===  ===  ===  ===  ===  ===  ===  ===  ====  =========
um      169  404  629  801  907  937  956  961  957  935  915  890  fall  fall
good    1    12   25   33   50   57   56   54   50   25   7    6    0     0
======  ===  ===  ===  ===  ===  ===  ===  ===  ===  ===  ===  ===  ====  =========

(falls at frames 17, 16 and 11: the saw sticks at the start of the stroke and the robot's push
against it moves the centre of pressure to the heels.) 11-13 N per hand cut deepest with the
most good frames; above, the cut saturates (the gullets clog and the admittance along the
blade shortens the stroke) while stick-slip and binding take the frames. A
difference between the hands matters little here: the hands hold one rigid saw, so the blade's
load is their sum and a 4 / 20 N stroke cuts like a 12 / 12 N one (55 and 56 good frames);
the ``uneven`` kind is poor because its heavy side changes and its total wanders.

A stroke in which the robot falls is not a usable recording: :func:`record_strokes` returns it
among the ``falls`` (with its ground truth), not among the strokes, and logs a warning.
"""

from __future__ import annotations

import dataclasses
import logging
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np
from scipy.ndimage import gaussian_filter1d

from latr.envs.tools.hacksaw import HacksawConfig, HacksawEnv, HacksawError

if TYPE_CHECKING:
    from latr.sound.dataset import StrokeDataset

logger = logging.getLogger(__name__)


@dataclass(frozen=True)
class StrokeKind:
    """How one kind of scripted stroke presses the saw (each stroke draws its own numbers)."""

    press: tuple[float, float]
    """Range of the stroke's mean press per hand [N], drawn uniformly per stroke."""
    label: int
    """1: the expert's sound (positive example), 0: a poor stroke (negative)."""
    balance: tuple[float, float] = (0.0, 0.0)
    """Range of the hands' difference ``(right - left) / (right + left)`` [-], drawn uniformly
    per stroke with a random sign."""
    wander: float = 0.05
    """Standard deviation of the slow relative wander of the total press within the stroke
    [-]."""
    wander_hz: float = 1.0
    """Bandwidth of the wander [Hz] (Gaussian smoothing of white noise)."""
    seesaw_hz: float = 0.0
    """The heavy hand changes sides at about this rate [Hz] (a random smooth signal through
    zero); 0: it stays on one side."""
    description: str = ""
    """What the stroke is."""

    def __post_init__(self) -> None:
        lo, hi = self.press
        if not 0 <= lo <= hi:
            raise HacksawError(
                f"StrokeKind.press must be (low, high), 0 <= low <= high [N], got {self.press!r}"
            )
        if self.label not in (0, 1):
            raise HacksawError(f"StrokeKind.label must be 0 or 1, got {self.label!r}")
        b0, b1 = self.balance
        if not 0 <= b0 <= b1 <= 1:
            raise HacksawError(f"StrokeKind.balance must lie in [0, 1], got {self.balance!r}")
        if self.wander < 0 or self.wander_hz <= 0 or self.seesaw_hz < 0:
            raise HacksawError("StrokeKind: wander >= 0, wander_hz > 0 and seesaw_hz >= 0")


KINDS: dict[str, StrokeKind] = {
    "expert": StrokeKind(
        (11.0, 13.0), 1, (0.0, 0.05), 0.05, 1.0, 0.0, "steady press near the sweep's best"
    ),
    "light": StrokeKind((1.0, 3.0), 0, (0.0, 0.1), 0.1, 1.0, 0.0, "too light: the teeth skate"),
    "hard": StrokeKind(
        (16.5, 18.0), 0, (0.0, 0.05), 0.03, 1.0, 0.0, "too hard: clogging, binding, stick-slip"
    ),
    "uneven": StrokeKind(
        (8.0, 12.0), 0, (0.6, 0.8), 0.5, 3.0, 1.5, "one hand bears down, then the other"
    ),
}
"""The scripted kinds of stroke (module docstring: their numbers and why)."""


class RecordedStroke(NamedTuple):
    """One scripted stroke and what the cutting model says about it.

    Attributes:
        kind: name in :data:`KINDS`.
        label: 1 = expert (positive example), 0 = poor.
        audio: the stroke's recording, ``float32 [T L]`` at 16 kHz (frame ``i`` is
            ``audio[i L : (i + 1) L]``, ``L`` = 320).
        pre_roll: the microphone before the stroke (room noise), ``float32 [P]``; the
            environment's causal windows of the first frames read it.
        press: the targets the script asked for per frame and hand (right, left), ``[T, 2]`` [N].
        seed: the environment's reset seed of this stroke.
        fell: the robot fell (the stroke stopped at frame ``frames``).
        fall_reason: why, or "".
        frames: frames played.
        depth_gain: depth of cut gained [m].
        regimes: share of the stroke's ticks in each cutting regime.
        mean_chip: mean chip per tooth over the sliding ticks [m].
        oracle: the oracle's verdict per frame, ``bool [T]``.
    """

    kind: str
    label: int
    audio: np.ndarray
    pre_roll: np.ndarray
    press: np.ndarray
    seed: int
    fell: bool
    fall_reason: str
    frames: int
    depth_gain: float
    regimes: dict[str, float]
    mean_chip: float
    oracle: np.ndarray

    @property
    def oracle_reward(self) -> int:
        """Frames the oracle judged good."""
        return int(self.oracle.sum())


class StrokeRecording(NamedTuple):
    """The result of :func:`record_strokes`.

    Attributes:
        strokes: the complete strokes (usable recordings).
        falls: the strokes in which the robot fell (reported, not part of the data).
    """

    strokes: tuple[RecordedStroke, ...]
    falls: tuple[RecordedStroke, ...]


def _smooth(rng: np.random.Generator, n: int, hz: float, frame_dt: float) -> np.ndarray:
    """Smooth noise ``[n]`` of unit standard deviation and bandwidth ~``hz``."""
    sigma = 1.0 / (2.0 * np.pi * hz * frame_dt)  # [frames]
    pad = int(4 * sigma) + 1
    x = gaussian_filter1d(rng.standard_normal(n + 2 * pad), sigma)[pad : pad + n]
    return x / max(float(np.std(x)), 1e-12)


def press_profile(
    kind: StrokeKind, rng: np.random.Generator, n_frames: int, frame_dt: float
) -> np.ndarray:
    """The press targets of one stroke of ``kind``, per frame and hand ``[n_frames, 2]`` [N].

    ``total(t) = 2 p (1 + wander w(t))``, shared as ``(1 + s(t) b) / 2`` and ``(1 - s(t) b) / 2``
    (right, left) with ``p`` and ``b`` drawn from ``kind.press`` and ``kind.balance``, ``w`` a
    smooth unit noise and ``s = ±1`` (or, with ``seesaw_hz``, a smooth signal through zero
    clipped to ``[-1, 1]``); negative values are set to 0.
    """
    p = rng.uniform(*kind.press)
    b = rng.uniform(*kind.balance) * rng.choice((-1.0, 1.0))
    w = _smooth(rng, n_frames, kind.wander_hz, frame_dt)
    if kind.seesaw_hz > 0:
        side = np.clip(2.0 * _smooth(rng, n_frames, kind.seesaw_hz, frame_dt), -1.0, 1.0)
    else:
        side = np.ones(n_frames)
    total = 2.0 * p * (1.0 + kind.wander * w)
    share = 0.5 * (1.0 + np.outer(side * b, [1.0, -1.0]))
    return np.maximum(total[:, None] * share, 0.0)


def play_stroke(env: HacksawEnv, press: np.ndarray, seed: int) -> dict[str, Any]:
    """Play one episode with the press targets ``press [T, 2]`` and return its ground truth.

    Returns:
        The last frame's ``info["stroke"]`` with ``audio``, ``pre_roll`` and ``fall_reason``
        added.
    """
    env.reset(seed=seed)
    info: dict[str, Any] = {}
    for target in press:
        _, _, terminated, truncated, info = env.step_target(target)
        if terminated or truncated:
            break
    if "stroke" not in info:
        raise HacksawError(f"the press profile has {len(press)} frames, the stroke needs more")
    audio, pre = env.recording()
    out = dict(info["stroke"])
    out["audio"], out["pre_roll"] = audio[pre:].copy(), audio[:pre].copy()
    out["fall_reason"] = info["fall_reason"]
    return out


def _recorder_config(config: HacksawConfig | None) -> HacksawConfig:
    c = config if config is not None else HacksawConfig()
    # the recorder needs no classifier: the data set is what trains one
    return dataclasses.replace(c, reward="oracle", keep_kerf=False)


def record_strokes(
    kind: str,
    n: int,
    seed: int,
    config: HacksawConfig | None = None,
    env: HacksawEnv | None = None,
) -> StrokeRecording:
    """Record ``n`` scripted strokes of ``kind``, each from uncut wood with its own synthesiser.

    Args:
        kind: a name in :data:`KINDS`.
        n: strokes to play (>= 1); those in which the robot falls are returned apart.
        seed: the only source of randomness (profiles and environment seeds).
        config: the environment (default ``HacksawConfig()``); recorded with the oracle reward
            and ``keep_kerf=False`` whatever it says.
        env: an environment to reuse (its config is used; it must have ``keep_kerf=False``).

    Returns:
        :class:`StrokeRecording`.

    Raises:
        HacksawError: an unknown kind (the message lists the valid ones), ``n < 1``, or an
            ``env`` that keeps its kerf.
    """
    if kind not in KINDS:
        raise HacksawError(f"unknown stroke kind {kind!r}; valid kinds: {list(KINDS)}")
    if isinstance(n, bool) or not isinstance(n, int) or n < 1:
        raise HacksawError(f"n must be an int >= 1, got {n!r}")
    if env is None:
        env = HacksawEnv(_recorder_config(config))
    elif env.config.keep_kerf:
        raise HacksawError("record_strokes needs an environment with keep_kerf=False")
    spec = KINDS[kind]
    rng = np.random.default_rng(seed)
    c = env.config
    strokes, falls = [], []
    for _ in range(n):
        press = press_profile(spec, rng, c.n_frames, c.frame_dt)
        episode_seed = int(rng.integers(2**31))
        out = play_stroke(env, press, episode_seed)
        rec = RecordedStroke(
            kind=kind,
            label=spec.label,
            audio=out["audio"],
            pre_roll=out["pre_roll"],
            press=press[: out["frames"]],
            seed=episode_seed,
            fell=bool(out["fell"]),
            fall_reason=str(out["fall_reason"]),
            frames=int(out["frames"]),
            depth_gain=float(out["depth_gain"]),
            regimes=dict(out["regimes"]),
            mean_chip=float(out["mean_chip"]),
            oracle=np.asarray(out["oracle"], dtype=bool),
        )
        if rec.fell:
            logger.warning(
                "%s stroke (seed %d) made the robot fall at frame %d (%s); not kept",
                kind,
                episode_seed,
                rec.frames,
                rec.fall_reason,
            )
            falls.append(rec)
        else:
            strokes.append(rec)
    return StrokeRecording(tuple(strokes), tuple(falls))


def to_dataset(strokes: list[RecordedStroke] | tuple[RecordedStroke, ...]) -> StrokeDataset:
    """The strokes as a :class:`latr.sound.dataset.StrokeDataset` (source ``hacksaw-env``).

    The oracle's per-frame verdicts go along as the data set's ``frame_labels``.

    Raises:
        HacksawError: a stroke in which the robot fell.
    """
    from latr.sound.dataset import StrokeDataset

    fallen = [i for i, s in enumerate(strokes) if s.fell]
    if fallen:
        raise HacksawError(f"strokes {fallen} made the robot fall; they are no recordings")
    # with its pre-roll, so that the causal windows of the first frames read room noise as
    # in the environment, not silence
    return StrokeDataset(
        tuple(np.concatenate([s.pre_roll, s.audio]) for s in strokes),
        np.array([s.label for s in strokes], dtype=np.int64),
        tuple(s.kind for s in strokes),
        "hacksaw-env",
        starts=np.array([len(s.pre_roll) for s in strokes], dtype=np.int64),
        frame_labels=tuple(s.oracle for s in strokes),
    )


def record_dataset(
    n: int = 240,
    seed: int = 0,
    config: HacksawConfig | None = None,
    progress: Callable[[str, int, int], None] | None = None,
) -> tuple[StrokeDataset, tuple[RecordedStroke, ...]]:
    """The classifier's data set (paper IV-B-1: 240 strokes, the expert sawing well and poorly).

    Half the strokes are ``expert`` (positive); the other half is split evenly over the poor
    kinds ``light``, ``hard`` and ``uneven`` (negative). Each kind is recorded with its own
    seed derived from ``seed``.

    Args:
        n: strokes in all (>= 8).
        seed: the only source of randomness.
        config: the environment (see :func:`record_strokes`).
        progress: called with (kind, strokes recorded of it, strokes wanted of it).

    Returns:
        The data set, and the strokes in which the robot fell (left out, reported).

    Raises:
        HacksawError: ``n < 8``.
    """
    if isinstance(n, bool) or not isinstance(n, int) or n < 8:
        raise HacksawError(f"a data set needs n >= 8 strokes, got {n!r}")
    poor = [k for k in KINDS if KINDS[k].label == 0]
    wanted = {"expert": n // 2} | {
        k: (n - n // 2) // len(poor) + (i < (n - n // 2) % len(poor)) for i, k in enumerate(poor)
    }
    env = HacksawEnv(_recorder_config(config))
    strokes: list[RecordedStroke] = []
    falls: list[RecordedStroke] = []
    for i, (kind, count) in enumerate(wanted.items()):
        rec = record_strokes(kind, count, seed=seed * 1000 + i, env=env)
        strokes += rec.strokes
        falls += rec.falls
        if progress is not None:
            progress(kind, len(rec.strokes), count)
    return to_dataset(strokes), tuple(falls)


class SweepRow(NamedTuple):
    """One constant-press stroke of :func:`press_sweep`.

    Attributes:
        press: press target of each hand [N].
        depth_gain: depth of cut [m].
        oracle_reward: oracle-good frames.
        regimes: share of the ticks per regime.
        mean_chip: mean chip per tooth over the sliding ticks [m].
        fell: the robot fell.
        frames: frames played.
    """

    press: float
    depth_gain: float
    oracle_reward: int
    regimes: dict[str, float]
    mean_chip: float
    fell: bool
    frames: int


def press_sweep(
    presses: list[float] | tuple[float, ...] | np.ndarray,
    config: HacksawConfig | None = None,
    seed: int = 0,
) -> list[SweepRow]:
    """One stroke per constant press (both hands alike) from uncut wood: what cuts well.

    Args:
        presses: press targets per hand [N].
        config: the environment (recorded with the oracle, ``keep_kerf=False``).
        seed: the environment's reset seed (the same for every press).
    """
    env = HacksawEnv(_recorder_config(config))
    rows = []
    for p in presses:
        out = play_stroke(env, np.full((env.config.n_frames, 2), float(p)), seed)
        rows.append(
            SweepRow(
                float(p),
                float(out["depth_gain"]),
                int(np.sum(out["oracle"])),
                dict(out["regimes"]),
                float(out["mean_chip"]),
                bool(out["fell"]),
                int(out["frames"]),
            )
        )
    return rows


__all__ = [
    "KINDS",
    "RecordedStroke",
    "StrokeKind",
    "StrokeRecording",
    "SweepRow",
    "play_stroke",
    "press_profile",
    "press_sweep",
    "record_strokes",
    "to_dataset",
]
