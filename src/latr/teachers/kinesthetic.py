"""A simulated person who teaches the hacksaw by pushing on the robot's forearms (paper IV-B-2).

"The human expert taught the robot by applying force to the link closer to the body than the
link with the robot's 6-axis sensor. By doing so, the resultant force of the force applied to
the tool by the human and the robot can be measured by the six-axis force sensor attached in
robot's wrist" (IV-B-2). During a teaching the controller tracks ``F_def`` (paper II-C) and the
person pushes on each forearm (:meth:`latr.envs.tools.hacksaw.HacksawEnv.run_teaching`); the
learner stores the states it measured, never the person's force or any action.

The person (:class:`PersonModel`)
---------------------------------
**Intent.** A good press per hand over the stroke: one profile of the scripted expert
(:func:`latr.envs.tools.hacksaw_data.press_profile` of ``KINDS["expert"]``: 11-13 N per hand,
hands within 5 %, a slow ±5 % wander), drawn anew for every teaching.

**From intent to a push.** The person pushes down (world -z) on each forearm. They know from
practice roughly how a push on this robot's arm shows at the wrist: ``p ≈ rest_press +
transmission * f`` (measured on the stiff teaching impedance, see below), and push

.. code-block:: text

    u_k = (p*_k - rest_press) / g_hat  +  c_k  +  drift_k  +  noise_k      (command, k >= d)
    f_k = f_(k-1) + (1 - exp(-dt / muscle_tau)) (max(u_k, 0) - f_(k-1))   (muscle lag)
    c_k = c_(k-1) + correction_gain (p*_(k-d) - p~_(k-d)) / g_hat          (k >= 2 d)

- ``d``: the **reaction delay**, drawn per teaching in ``reaction_delay`` (150-250 ms, 8-12
  frames of 20 ms): the person starts pushing ``d`` frames after the stroke starts and feels
  the press ``p~`` (the wrist's press reaction, what the person feels through the saw) ``d``
  frames late; the slow integral correction ``c`` acts on that delayed error only once the
  push itself can be felt (``k >= 2 d``). With ``correction_gain`` 0.05 per frame the
  correction's time constant is 20 frames (0.4 s), well inside the stability limit of an
  integral loop with a delay of d frames (about π / (2 d + 1), 0.15 per frame for d = 10).
- ``g_hat``: the person's belief of the transmission, off by a factor drawn per teaching and hand
  in ``1 ± transmission_error`` (± 20 %): one day's feel for the robot's arm.
- ``drift``: slow wander of the push (attention, fatigue), smooth noise of ``drift_std`` N and
  bandwidth ``drift_hz``, per hand.
- ``noise``: force noise, white per frame, signal-dependent (motor noise grows with the force,
  Harris & Wolpert 1998): ``noise_std + noise_fraction * f``.
- ``muscle_tau``: a first-order lag of the push (80 ms).
- **lapse**: with probability ``lapse_probability`` per teaching the person's hands slip off the
  forearms for ``lapse_duration`` (0.2-0.6 s) at a random moment of the stroke (no push).

**The success input.** "We created an interface to input whether the teaching was successful,
and if it failed, we did not save the data" (IV-B-2). After the stroke the person judges it:
failed if the robot fell, if the saw cut less than ``min_depth`` (0.8 mm; a stroke on ``F_def``
alone cuts about 0.6 mm, a good taught one 0.85-0.95 mm), or if fewer than ``min_good_frames``
(30 of 80) frames cut well by the oracle of the cutting model (what the expert hears and
sees). A failed teaching is returned as ``None`` and LATR stores nothing.

Measured response of the teaching set-up (default ``HacksawConfig``, seed 0, a constant push
on both forearms ramped in over 10 frames; mean wrist press per hand from frame 11):

======================  ====  ====  ====  ====  ====  ====
push per forearm [N]    0     10    20    30    40    60
wrist press [N]         7.6   9.2   10.8  12.4  14.0  17.1
oracle-good frames      34    44    42    38    37    23
depth of cut [mm]       0.62  0.79  0.89  0.94  0.95  0.91
======================  ====  ====  ====  ====  ====  ====

hence ``rest_press`` 7.5 N and ``transmission`` 0.16: an intent of 12 N per hand needs a push
of about 28 N per forearm.

The hidden actions
------------------
The learner's actions change its *target* press per hand by one of ``action_steps`` (+1, +0.5,
0, -0.5, -1 N) a frame. The teacher's equivalent action is the one the learner would have needed
for its target to follow the press the teaching *realised*, as the wrist sensors measured it:
with ``p_t`` the press reaction of each hand in state ``s_t`` (features 16 and 18, the newest
frame's right and left press), a tracking target ``T_0 = p_0`` and for ``t = 0 .. T-1``

.. code-block:: text

    i_h = argmin_i | action_steps[i] - (p_(t+1),h - T_t,h) |   (ties: the step nearer zero)
    T_(t+1) = clip(T_t + action_steps[i], target_limits)
    a_t = n_steps * i_right + i_left                          (the environment's indexing)

so the changes are rounded to the action grid with the rounding error carried over (a slow
rise of 0.2 N a frame becomes +0.5 N every 2-3 frames, not a run of "keep"), and a faster change
than ±1 N a frame saturates at ±1 N. The target starts at the measured press, not at
``F_def``: the hidden actions describe how the press changed, which is what the estimator can
see in (s, s'). They go to ``Demonstration.hidden_actions`` only, to score the action estimator
(``estimator/demo_accuracy``); LATR learns from its estimator's labels.

Every random draw comes from the generator passed to :meth:`KinestheticTeacher.demonstrate`, in
a fixed order, so a teaching is reproducible from the generator's state.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import TYPE_CHECKING, Any, NamedTuple, TypeVar

import numpy as np

from latr.core.teacher import Demonstration, TeachingError
from latr.envs.tools import hacksaw_data as hd
from latr.envs.tools.hacksaw import HacksawConfig, HacksawEnv

if TYPE_CHECKING:
    from latr.teachers.kinesthetic_kanna import KannaPerson

SEED_HIGH = 2**31 - 1
"""Exclusive upper bound of the episode seeds a teaching draws."""

E = TypeVar("E")

PRESS_FEATURES = (16, 18)
"""State indices of the newest frame's right and left press reaction (5 features x 4 frames)."""

OUTCOMES = ("stored", "fell", "shallow", "poor")
"""Outcomes of a teaching: stored, or failed because the robot fell, the cut was too shallow, or
too few frames cut well."""


@dataclass(frozen=True)
class PersonModel:
    """How the simulated person pushes on the forearms and judges a teaching (module docstring)."""

    intent: str = "expert"
    """Stroke kind of :data:`latr.envs.tools.hacksaw_data.KINDS` the person means to press: a new
    profile of it per teaching."""
    rest_press: float = 7.5
    """The person's belief of the wrist press without a push [N] (measured: 7.6 N, stiff
    teaching impedance on ``F_def``)."""
    transmission: float = 0.16
    """The person's belief of the wrist press per N of push on the forearm [-] (measured:
    0.16)."""
    transmission_error: float = 0.2
    """Per teaching and hand, the belief is off by a factor in ``1 ± transmission_error``."""
    reaction_delay: tuple[float, float] = (0.15, 0.25)
    """Range of the reaction delay [s], drawn per teaching (human reaction to a haptic cue:
    150-250 ms)."""
    correction_gain: float = 0.05
    """Integral correction of the felt press error per frame [-] (0: open loop)."""
    muscle_tau: float = 0.08
    """Time constant of the push's rise and fall [s]."""
    noise_std: float = 0.5
    """Force noise of the push, white per frame, constant part [N]."""
    noise_fraction: float = 0.05
    """Force noise, part proportional to the push [-] (signal-dependent motor noise)."""
    drift_std: float = 3.0
    """Slow drift of the push [N] (about 0.5 N at the wrist)."""
    drift_hz: float = 0.3
    """Bandwidth of the drift [Hz]."""
    max_force: float = 80.0
    """Largest push per forearm [N]."""
    lapse_probability: float = 0.05
    """Chance per teaching that the hands slip off the forearms for a moment."""
    lapse_duration: tuple[float, float] = (0.2, 0.6)
    """Range of a lapse's length [s]."""
    min_depth: float = 0.8e-3
    """The success input: the stroke must cut at least this deep [m]."""
    min_good_frames: int = 30
    """The success input: at least this many frames must cut well (the oracle's verdict)."""

    def __post_init__(self) -> None:
        if self.intent not in hd.KINDS:
            raise TeachingError(
                f"PersonModel.intent {self.intent!r} is no stroke kind; valid: {list(hd.KINDS)}"
            )
        positive = ("transmission", "muscle_tau", "drift_hz", "max_force")
        for name in (
            "rest_press",
            "noise_std",
            "noise_fraction",
            "drift_std",
            "correction_gain",
            "min_depth",
            *positive,
        ):
            value = getattr(self, name)
            least = "> 0" if name in positive else ">= 0"
            if not (
                isinstance(value, int | float)
                and math.isfinite(value)
                and (value > 0 if name in positive else value >= 0)
            ):
                raise TeachingError(
                    f"PersonModel.{name} must be a finite number {least}, got {value!r}"
                )
        for name, hi in (("transmission_error", 1.0), ("lapse_probability", 1.0)):
            value = getattr(self, name)
            closed = name == "lapse_probability"
            if not (0 <= value <= hi if closed else 0 <= value < hi):
                raise TeachingError(
                    f"PersonModel.{name} must lie in [0, 1{']' if closed else ')'}, got {value!r}"
                )
        for name in ("reaction_delay", "lapse_duration"):
            lo, hi = getattr(self, name)
            if not 0 <= lo <= hi:
                raise TeachingError(
                    f"PersonModel.{name} must be (low, high), 0 <= low <= high [s], "
                    f"got {getattr(self, name)!r}"
                )
        if isinstance(self.min_good_frames, bool) or not isinstance(self.min_good_frames, int):
            raise TeachingError(
                f"PersonModel.min_good_frames must be an int, got {self.min_good_frames!r}"
            )

    def to_dict(self) -> dict[str, Any]:
        """JSON-able form."""
        return asdict(self)


class TeachingRecord(NamedTuple):
    """What one teaching was (the teacher's log, :attr:`KinestheticTeacher.records`).

    Attributes:
        seed: the episode's reset seed.
        outcome: one of :data:`OUTCOMES` (``stored`` or why the person judged it failed).
        delay: the reaction delay [s].
        intent_press: the intended press, mean per hand (right, left) [N].
        push: the mean push per forearm once the person reacted [N].
        press: the realised wrist press, mean per hand from the reaction on [N].
        lapse: the hands slipped off for a moment.
        good_frames: frames that cut well (oracle).
        depth_gain: depth of cut of the stroke [m].
        reward: the environment's reward of the stroke (its judge).
        fell: the robot fell.
    """

    seed: int
    outcome: str
    delay: float
    intent_press: tuple[float, float]
    push: tuple[float, float]
    press: tuple[float, float]
    lapse: bool
    good_frames: int
    depth_gain: float
    reward: float
    fell: bool


def hidden_actions(
    press: np.ndarray,
    steps: tuple[float, ...] | np.ndarray,
    limits: tuple[float, float] = (-math.inf, math.inf),
) -> np.ndarray:
    """The action indices whose target follows a realised press path (module docstring).

    Args:
        press: realised press per hand (right, left) of the states ``s_0 .. s_T``, ``[T + 1, 2]``
            [N].
        steps: the changes of one hand's target per action index [N] (``action_steps``).
        limits: clamp of the tracking target [N] (``target_limits``).

    Returns:
        ``int64 [T]``: ``a_t = len(steps) * i_right + i_left``.
    """
    p = np.asarray(press, dtype=float)
    s = np.asarray(steps, dtype=float)
    if p.ndim != 2 or p.shape[1] != 2 or len(p) < 1:
        raise TeachingError(f"press must be [T + 1, 2] (right, left) [N], got shape {p.shape}")
    # ties between two steps go to the one nearer zero: order the candidates by |step|
    order = np.argsort(np.abs(s), kind="stable")
    target = p[0].copy()
    out = np.empty(len(p) - 1, dtype=np.int64)
    for t in range(len(p) - 1):
        wanted = p[t + 1] - target
        idx = order[np.argmin(np.abs(s[order][None, :] - wanted[:, None]), axis=1)]
        target = np.clip(target + s[idx], *limits)
        out[t] = len(s) * idx[0] + idx[1]
    return out


def _smooth(rng: np.random.Generator, n: int, hz: float, dt: float) -> np.ndarray:
    """Smooth noise of unit standard deviation and bandwidth ~``hz``, ``[n, 2]``."""
    sigma = 1.0 / (2.0 * np.pi * hz * dt)  # [frames]
    pad = int(4 * sigma) + 1
    from scipy.ndimage import gaussian_filter1d

    x = gaussian_filter1d(rng.standard_normal((n + 2 * pad, 2)), sigma, axis=0)[pad : pad + n]
    return x / np.maximum(np.std(x, axis=0), 1e-12)


class _Push:
    """One teaching's person: ``f(frame, state) -> [2, 3]`` forearm forces (module docstring).

    ``intent`` is the press the person means per frame and hand ``[T, 2]`` [N] (drawn by the
    caller, first of the teaching's draws); ``person`` gives the rest of the person
    (:class:`PersonModel` or :class:`KannaPerson`: ``rest_press`` and ``transmission`` a number
    or one per hand); ``lift`` the largest upward pull on a forearm [N] (0: push only).
    """

    def __init__(
        self,
        person: PersonModel | KannaPerson,
        intent: np.ndarray,
        rng: np.random.Generator,
        n_frames: int,
        dt: float,
        lift: float = 0.0,
    ) -> None:
        p = person
        self.person, self.dt = p, dt
        self.rest = np.asarray(p.rest_press, dtype=float)
        self.lower = -lift if lift > 0 else 0.0
        # the draws, always all of them and in this order (reproducible teachings)
        self.intent = intent  # [T, 2]
        self.delay_s = float(rng.uniform(*p.reaction_delay))
        self.gain = np.asarray(p.transmission, dtype=float) * rng.uniform(
            1 - p.transmission_error, 1 + p.transmission_error, size=2
        )
        self.drift = p.drift_std * _smooth(rng, n_frames, p.drift_hz, dt)
        self.white = rng.standard_normal((n_frames, 2))
        lapse = bool(rng.random() < p.lapse_probability)
        lapse_start = int(rng.integers(n_frames))
        lapse_len = max(1, round(rng.uniform(*p.lapse_duration) / dt))
        self.active = np.ones(n_frames, dtype=bool)
        self.lapse = lapse
        if lapse:
            self.active[lapse_start : lapse_start + lapse_len] = False
        self.d = max(0, round(self.delay_s / dt))
        self.alpha = 1.0 - math.exp(-dt / p.muscle_tau)
        self.felt: list[np.ndarray] = []
        self.force = np.zeros(2)
        self.correction = np.zeros(2)
        self.pushes = np.zeros((n_frames, 2))

    def __call__(self, k: int, state: np.ndarray) -> np.ndarray:
        p, d = self.person, self.d
        self.felt.append(np.asarray(state, dtype=float)[list(PRESS_FEATURES)])
        command = np.zeros(2)
        if k >= d and self.active[k]:
            if k >= 2 * d:  # the push itself can be felt: correct the delayed press error
                error = self.intent[k - d] - self.felt[k - d]
                self.correction += p.correction_gain * error / self.gain
            command = (self.intent[k] - self.rest) / self.gain + self.correction
            command += self.drift[k]
            command += (p.noise_std + p.noise_fraction * np.abs(command)) * self.white[k]
            command = np.clip(command, self.lower, p.max_force)
        self.force += self.alpha * (command - self.force)
        self.pushes[k] = self.force
        out = np.zeros((2, 3))
        out[:, 2] = -self.force  # down (up where negative) on the (right, left) forearm, world z
        return out


class KinestheticTeacher:
    """Hacksaw teachings by a simulated person pushing on the forearms (paper IV-B-2).

    Implements :class:`latr.core.teacher.Teacher`. The teaching runs in the teacher's own
    environment (never the learner's, whose episode it would disturb), made from the learner's
    configuration so that states and rewards mean the same.

    Args:
        config: the hacksaw environment's configuration (the learner's); default
            ``HacksawConfig()``.
        person: the person (default :class:`PersonModel`).
        env: an environment to teach in instead of a new one (its config is used).
        source: label of the demonstrations.

    Attributes:
        records: one :class:`TeachingRecord` per teaching, failed ones included.
    """

    def __init__(
        self,
        config: HacksawConfig | None = None,
        person: PersonModel | None = None,
        env: HacksawEnv | None = None,
        source: str = "kinesthetic",
    ) -> None:
        self.env: HacksawEnv = teaching_env(HacksawEnv, config, env)
        self.config = self.env.config
        self.person = person if person is not None else PersonModel()
        self.observation_space = self.env.observation_space
        self.action_space = self.env.action_space
        self.source = source
        self.records: list[TeachingRecord] = []

    def demonstrate(self, rng: np.random.Generator) -> Demonstration | None:
        """One teaching stroke; ``None`` when the person judges it failed (not stored).

        Args:
            rng: the learner's generator; every draw of the teaching comes from it.

        Returns:
            The states, rewards and episode ends of the stroke (the realised-press actions in
            ``hidden_actions`` only; ``info`` holds the seed, delay, intended and realised press,
            good frames and depth), or ``None``.
        """
        c, p = self.config, self.person
        seed = int(rng.integers(SEED_HIGH))
        intent = hd.press_profile(hd.KINDS[p.intent], rng, c.n_frames, c.frame_dt)
        push = _Push(p, intent, rng, c.n_frames, c.frame_dt)
        run = self.env.run_teaching(push, seed=seed)
        stroke = run.infos[-1]["stroke"]
        n = len(run.rewards)
        fell = bool(stroke["fell"])
        good = int(stroke["oracle_reward"])
        depth = float(stroke["depth_gain"])
        if fell:
            outcome = "fell"
        elif depth < p.min_depth:
            outcome = "shallow"
        elif good < p.min_good_frames:
            outcome = "poor"
        else:
            outcome = "stored"
        press = run.states[:, list(PRESS_FEATURES)].astype(float)
        after = slice(min(push.d, n - 1), n)
        record = TeachingRecord(
            seed=seed,
            outcome=outcome,
            delay=push.delay_s,
            intent_press=_pair(push.intent[:n].mean(axis=0)),
            push=_pair(push.pushes[after].mean(axis=0)),
            press=_pair(press[1:][after].mean(axis=0)),
            lapse=push.lapse,
            good_frames=good,
            depth_gain=depth,
            reward=float(np.sum(run.rewards)),
            fell=fell,
        )
        self.records.append(record)
        if outcome != "stored":
            return None  # the person enters "failed": nothing is saved (paper IV-B-2)
        return state_only_demonstration(
            run,
            press,
            c,
            self.source,
            {
                "seed": float(seed),
                "delay_s": record.delay,
                "intent_press": float(np.mean(record.intent_press)),
                "press": float(np.mean(record.press)),
                "push": float(np.mean(record.push)),
                "good_frames": float(good),
                "depth_gain": depth,
                "lapse": float(record.lapse),
            },
        )

    def describe(self) -> dict[str, Any]:
        """The person and a summary of the teachings so far (for a run's ``summary.json``)."""
        recs = self.records
        counts = {o: sum(r.outcome == o for r in recs) for o in OUTCOMES}
        stored = [r for r in recs if r.outcome == "stored"]

        def mean(values: list[float]) -> float | None:
            return round(float(np.mean(values)), 4) if values else None

        return {
            "person": self.person.to_dict(),
            "teachings": len(recs),
            "outcomes": counts,
            "lapses": sum(r.lapse for r in recs),
            "stored_mean_press": mean([float(np.mean(r.press)) for r in stored]),
            "stored_mean_push": mean([float(np.mean(r.push)) for r in stored]),
            "stored_mean_good_frames": mean([r.good_frames for r in stored]),
            "stored_mean_depth_mm": mean([1e3 * r.depth_gain for r in stored]),
        }


def teaching_env(kind: type[E], config: Any, env: E | None) -> E:
    """The teacher's own environment: ``env``, or a new ``kind(config)``.

    Raises:
        TeachingError: ``env`` of another config than ``config``.
    """
    if env is None:
        return kind(config)  # type: ignore[call-arg]
    if config is not None and env.config != config:  # type: ignore[attr-defined]
        raise TeachingError("give either config or an env of that config, not another one")
    return env


def state_only_demonstration(
    run: Any, press: np.ndarray, config: Any, source: str, info: dict[str, float]
) -> Demonstration:
    """A teaching run as the learner stores it.

    The states, rewards and episode ends; the realised-press actions (:func:`hidden_actions`)
    go to ``hidden_actions`` only.
    """
    return Demonstration(
        obs=run.states[:-1].copy(),
        next_obs=run.states[1:].copy(),
        rewards=run.rewards.astype(np.float32),
        terminated=run.terminated.copy(),
        truncated=run.truncated.copy(),
        hidden_actions=hidden_actions(press, config.action_steps, config.target_limits),
        source=source,
        info=info,
    )


def _pair(x: np.ndarray) -> tuple[float, float]:
    return (round(float(x[0]), 4), round(float(x[1]), 4))


__all__ = [
    "OUTCOMES",
    "PRESS_FEATURES",
    "KinestheticTeacher",
    "PersonModel",
    "TeachingRecord",
    "hidden_actions",
]
