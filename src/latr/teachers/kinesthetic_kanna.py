"""A simulated person who teaches the kanna by pushing on the robot's arms (paper IV-C-1, Fig. 10).

"The teaching of the planer operation was performed by the human holding the upper arm of the
robot and correcting the force to apply while the robot was operating the planer" (IV-C-1).
During a teaching the controller tracks ``F_def`` (paper II-C) and the person pushes on each arm
(:meth:`latr.envs.tools.kanna.KannaEnv.run_teaching`); the learner stores the states it
measured, never the person's force or any action. On this robot the push goes on the forearms:
a push on the upper arm barely reaches the wrists (the measurements are in
:mod:`latr.envs.tools.kanna`'s docstring).

The person (:class:`KannaPerson`)
---------------------------------
**Intent.** What a person who planes knows: press the head of the kanna (the left hand) firmly
and keep the tail (the right hand) light, so that the sole stays seated in front of the mouth
and the blade neither skips nor digs in. Per teaching a level per hand is drawn in
``intent_right`` (4-6 N) and ``intent_left`` (17-21 N), with a slow common wander of
``wander`` (±5 %, 1 Hz). The environment's constant-press map (``scripts/kanna_press_map.py``)
has 3/12, 5/15 and 10/20 N succeed and ``F_def``'s 4/4 N skip.

**From intent to a push.** As the hacksaw's person (:mod:`latr.teachers.kinesthetic`: reaction
delay, belief of the transmission off by ±20 %, slow integral correction of the felt press,
drift, signal-dependent noise, muscle lag, lapses), with a rest press and a transmission per
hand, measured on the stiff teaching impedance (seed 0, push ramped in over 10 frames, mean
wrist press from frame 11):

==============================  =====  =====  =====  =====  =====
push down right / left [N]      0/0    -20/0  -40/0  0/40   0/80
wrist press right / left [N]    8.6/4.6 6.6/4.9 4.6/5.4 8.4/10.8 8.0/16.9
==============================  =====  =====  =====  =====  =====

hence ``rest_press`` (8.6, 4.6) N and ``transmission`` (0.10, 0.154): the person presses the left
forearm down with about 90 N and lifts the right one by about 35 N (a negative push: the tail is
held back). Pushes are bounded by ``max_force`` down and ``max_lift`` up.

**The success input.** The person is the expert: a teaching is stored when the stroke was
handled correctly by the environment's own criterion (:class:`latr.envs.tools.kanna.ExpertConfig`,
``info["is_success"]``); a fall or a failed stroke is rejected and nothing is stored (paper
IV-B-2's interface, used for the kanna too).

The hidden actions are :func:`latr.teachers.kinesthetic.hidden_actions` of the realised press,
for scoring the estimator only. Every random draw comes from the generator passed to
:meth:`KannaTeacher.demonstrate`, in a fixed order.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Any, NamedTuple

import numpy as np

from latr.core.teacher import Demonstration, TeachingError
from latr.envs.tools.kanna import KannaConfig, KannaEnv
from latr.teachers.kinesthetic import (
    PRESS_FEATURES,
    SEED_HIGH,
    _pair,
    _Push,
    _smooth,
    state_only_demonstration,
    teaching_env,
)

KANNA_OUTCOMES = ("stored", "fell", "failed")
"""Outcomes of a kanna teaching: stored, or rejected because the robot fell or the stroke
failed the expert's criterion."""


def _check_range(name: str, value: tuple[float, float]) -> None:
    lo, hi = value
    if not (math.isfinite(lo) and math.isfinite(hi) and 0 <= lo <= hi):
        raise TeachingError(
            f"KannaPerson.{name} must be (low, high), 0 <= low <= high, got {value!r}"
        )


@dataclass(frozen=True)
class KannaPerson:
    """How the simulated person pushes on the arms and judges a kanna teaching (module doc)."""

    intent_right: tuple[float, float] = (4.0, 6.0)
    """Range of the intended press of the right hand (the kanna's tail) [N], drawn per teaching."""
    intent_left: tuple[float, float] = (17.0, 21.0)
    """Range of the intended press of the left hand (the kanna's head) [N], drawn per teaching."""
    wander: float = 0.05
    """Slow relative wander of the intended press, common to both hands [-]."""
    wander_hz: float = 1.0
    """Bandwidth of the wander [Hz]."""
    rest_press: tuple[float, float] = (8.6, 4.6)
    """The person's belief of the wrist press without a push, per hand [N] (measured)."""
    transmission: tuple[float, float] = (0.10, 0.154)
    """The person's belief of the wrist press per N of push on each forearm [-] (measured)."""
    transmission_error: float = 0.2
    """Per teaching and hand, the belief is off by a factor in ``1 ± transmission_error``."""
    reaction_delay: tuple[float, float] = (0.15, 0.25)
    """Range of the reaction delay [s], drawn per teaching."""
    correction_gain: float = 0.05
    """Integral correction of the felt press error per frame [-] (0: open loop)."""
    muscle_tau: float = 0.08
    """Time constant of the push's rise and fall [s]."""
    noise_std: float = 0.5
    """Force noise of the push, white per frame, constant part [N]."""
    noise_fraction: float = 0.05
    """Force noise, part proportional to the push [-]."""
    drift_std: float = 3.0
    """Slow drift of the push [N]."""
    drift_hz: float = 0.3
    """Bandwidth of the drift [Hz]."""
    max_force: float = 140.0
    """Largest downward push per forearm [N] (a person leaning on the arm)."""
    max_lift: float = 60.0
    """Largest upward pull per forearm [N] (holding the tail back)."""
    lapse_probability: float = 0.05
    """Chance per teaching that the hands slip off the arms for a moment."""
    lapse_duration: tuple[float, float] = (0.2, 0.6)
    """Range of a lapse's length [s]."""

    def __post_init__(self) -> None:
        for name in ("intent_right", "intent_left", "reaction_delay", "lapse_duration"):
            _check_range(name, getattr(self, name))
        for name in ("rest_press", "transmission"):
            pair = getattr(self, name)
            positive = name == "transmission"
            if len(pair) != 2 or not all(
                math.isfinite(x) and (x > 0 if positive else x >= 0) for x in pair
            ):
                raise TeachingError(
                    f"KannaPerson.{name} must be two finite numbers "
                    f"{'> 0' if positive else '>= 0'} (right, left), got {pair!r}"
                )
        for name in ("muscle_tau", "wander_hz", "drift_hz", "max_force"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise TeachingError(
                    f"KannaPerson.{name} must be a finite number > 0, got {value!r}"
                )
        for name in ("wander", "noise_std", "noise_fraction", "drift_std", "correction_gain"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0):
                raise TeachingError(
                    f"KannaPerson.{name} must be a finite number >= 0, got {value!r}"
                )
        if not (math.isfinite(self.max_lift) and self.max_lift >= 0):
            raise TeachingError(f"KannaPerson.max_lift must be >= 0, got {self.max_lift!r}")
        if not 0 <= self.transmission_error < 1:
            raise TeachingError(
                "KannaPerson.transmission_error must lie in [0, 1), got "
                f"{self.transmission_error!r}"
            )
        if not 0 <= self.lapse_probability <= 1:
            raise TeachingError(
                f"KannaPerson.lapse_probability must lie in [0, 1], got {self.lapse_probability!r}"
            )

    def intent(self, rng: np.random.Generator, n_frames: int, dt: float) -> np.ndarray:
        """The press the person means per frame and hand ``[n_frames, 2]`` [N] (module doc)."""
        level = np.array([rng.uniform(*self.intent_right), rng.uniform(*self.intent_left)])
        wander = _smooth(rng, n_frames, self.wander_hz, dt)[:, 0]
        return level[None, :] * (1.0 + self.wander * wander[:, None])

    def to_dict(self) -> dict[str, Any]:
        """JSON-able form."""
        return asdict(self)


class KannaTeachingRecord(NamedTuple):
    """What one kanna teaching was (:attr:`KannaTeacher.records`).

    Attributes:
        seed: the episode's reset seed.
        outcome: one of :data:`KANNA_OUTCOMES`.
        failures: the expert's missed criteria (empty when stored).
        delay: the reaction delay [s].
        intent_press: the intended press, mean per hand (right, left) [N].
        push: the mean push per forearm once the person reacted (down positive) [N].
        press: the realised wrist press, mean per hand from the reaction on [N].
        lapse: the hands slipped off for a moment.
        shaving_length: length shaved [m].
        mean_thickness: mean shaving thickness [m].
        reward: the environment's reward of the stroke (+1 / -1).
        fell: the robot fell.
    """

    seed: int
    outcome: str
    failures: tuple[str, ...]
    delay: float
    intent_press: tuple[float, float]
    push: tuple[float, float]
    press: tuple[float, float]
    lapse: bool
    shaving_length: float
    mean_thickness: float
    reward: float
    fell: bool


class KannaTeacher:
    """Kanna teachings by a simulated person pushing on the arms (paper IV-C-1, Fig. 10).

    Implements :class:`latr.core.teacher.Teacher`. The teaching runs in the teacher's own
    environment, made from the learner's configuration so that states and rewards mean the same.

    Args:
        config: the kanna environment's configuration (the learner's); default ``KannaConfig()``.
        person: the person (default :class:`KannaPerson`).
        env: an environment to teach in instead of a new one (its config is used).
        source: label of the demonstrations.

    Attributes:
        records: one :class:`KannaTeachingRecord` per teaching, rejected ones included.
    """

    def __init__(
        self,
        config: KannaConfig | None = None,
        person: KannaPerson | None = None,
        env: KannaEnv | None = None,
        source: str = "kinesthetic",
    ) -> None:
        self.env: KannaEnv = teaching_env(KannaEnv, config, env)
        self.config = self.env.config
        self.person = person if person is not None else KannaPerson()
        self.observation_space = self.env.observation_space
        self.action_space = self.env.action_space
        self.source = source
        self.records: list[KannaTeachingRecord] = []

    def demonstrate(self, rng: np.random.Generator) -> Demonstration | None:
        """One teaching stroke; ``None`` when the person rejects it (nothing is stored).

        Args:
            rng: the learner's generator; every draw of the teaching comes from it.

        Returns:
            The states, rewards and episode ends of the stroke (the realised-press actions in
            ``hidden_actions`` only), or ``None``.
        """
        c, p = self.config, self.person
        seed = int(rng.integers(SEED_HIGH))
        intent = p.intent(rng, c.n_frames, c.frame_dt)
        push = _Push(p, intent, rng, c.n_frames, c.frame_dt, lift=p.max_lift)
        run = self.env.run_teaching(push, seed=seed)
        last = run.infos[-1]
        stroke = last["stroke"]
        n = len(run.rewards)
        fell = bool(stroke["fell"])
        outcome = "fell" if fell else ("stored" if last["is_success"] else "failed")
        press = run.states[:, list(PRESS_FEATURES)].astype(float)
        after = slice(min(push.d, n - 1), n)
        record = KannaTeachingRecord(
            seed=seed,
            outcome=outcome,
            failures=tuple(last["failures"]),
            delay=push.delay_s,
            intent_press=_pair(intent[:n].mean(axis=0)),
            push=_pair(push.pushes[after].mean(axis=0)),
            press=_pair(press[1:][after].mean(axis=0)),
            lapse=push.lapse,
            shaving_length=float(stroke["shaving_length"]),
            mean_thickness=float(stroke["mean_thickness"]),
            reward=float(np.sum(run.rewards)),
            fell=fell,
        )
        self.records.append(record)
        if outcome != "stored":
            return None  # rejected: nothing is saved (paper IV-B-2's interface)
        return state_only_demonstration(
            run,
            press,
            c,
            self.source,
            {
                "seed": float(seed),
                "delay_s": record.delay,
                "press_right": record.press[0],
                "press_left": record.press[1],
                "push_right": record.push[0],
                "push_left": record.push[1],
                "shaving_length": record.shaving_length,
                "lapse": float(record.lapse),
            },
        )

    def describe(self) -> dict[str, Any]:
        """The person and a summary of the teachings so far (for a run's ``summary.json``)."""
        recs = self.records
        stored = [r for r in recs if r.outcome == "stored"]

        def mean(values: list[Any]) -> Any:
            if not values:
                return None
            return [round(float(x), 4) for x in np.mean(np.asarray(values, float), axis=0)]

        return {
            "person": self.person.to_dict(),
            "teachings": len(recs),
            "outcomes": {o: sum(r.outcome == o for r in recs) for o in KANNA_OUTCOMES},
            "lapses": sum(r.lapse for r in recs),
            "stored_mean_press": mean([r.press for r in stored]),
            "stored_mean_push": mean([r.push for r in stored]),
            "stored_mean_shaving_mm": (
                round(1e3 * float(np.mean([r.shaving_length for r in stored])), 2)
                if stored
                else None
            ),
        }


__all__ = ["KANNA_OUTCOMES", "KannaPerson", "KannaTeacher", "KannaTeachingRecord"]
