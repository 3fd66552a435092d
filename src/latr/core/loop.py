"""Learning with Active Teaching Request around any off-policy learner (paper III, Algorithm 1).

LATR adds three steps to an off-policy algorithm with a replay buffer D_exp::

    for e = 1 .. M:                                               Algorithm 1
        if checkTeaching(D_exp) and e mod m == 0:                 lines 4-8  start_episode
            ask the teacher; store the state transitions in D_demo; e_prev <- e
        N_demo <- floor(N_demo_ini - r_d (e - e_prev))            Alg. 3, line 2
        for each frame:
            act, observe, store in D_exp                          lines 12-13 (the learner)
            update from D_exp                                     line 14     (the learner)
            N_demo updates from D_demo                            line 15     demo_updates_due
        fit f on D_exp; relabel D_demo with f                     line 17     end_episode

:class:`LATRLoop` keeps everything of these steps that is LATR's own -- the trigger (Algorithm 2,
:mod:`latr.core.trigger`), the N_demo schedule (Algorithm 3, :mod:`latr.core.schedule`), the
demonstration buffer, the action estimator (Algorithm 4, :mod:`latr.core.estimator`), the
teacher, the counters and the per-episode log -- and knows nothing of the learner's networks.
A backend calls it at the three places above:

- :meth:`LATRLoop.start_episode` before the first frame of episode e (lines 4-8),
- :meth:`LATRLoop.demo_updates_due` after each update from D_exp: how many updates from D_demo
  to make now (line 15; N_demo per replay update, 0 while D_demo is empty or unlabelled),
  :meth:`LATRLoop.sample_demo` for their minibatches and :meth:`LATRLoop.count_demo_updates`
  once they are made,
- :meth:`LATRLoop.observe` after each frame, and :meth:`LATRLoop.end_episode` once the last
  frame's updates are done (line 17), which also starts the next episode.

What LATR needs from the learner is :class:`Learner`: its replay transitions (to fit f), its
action representation (to score f against a teacher's hidden actions) and a logger.
:func:`run_episode` is Algorithm 1 for one episode over a learner that also acts, stores and
updates (:class:`OffPolicyLearner`); the Stable-Baselines3 adapter (:mod:`latr.learners.sb3`)
calls the same methods from inside SB3's own loop, and the fast backend
(:mod:`latr.learners.fast`) once per run of its batch.

Two choices the paper leaves open are made here (the others are :class:`LATRConfig`'s):

- a new teaching is labelled as soon as it is stored, with the estimator trained at the end of
  the previous episode, so that the teaching episode (when N_demo is highest) can use it;
- ``checkTeaching`` reads the totals of the learner's own finished episodes (teachings are not
  episodes of the learner and add no reward to that list).

Without a teacher nothing is ever stored in the demonstration buffer, no demonstration update is
made, and the estimator draws only from its own generators, so the learner runs exactly as the
plain algorithm with the same seed.
"""

from __future__ import annotations

import logging
import math
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, fields, replace
from typing import Any, NamedTuple, Protocol, TypeVar

import gymnasium as gym
import numpy as np

from latr.core.demo_buffer import DemonstrationBuffer, DemoTransitions
from latr.core.estimator import ActionEstimator, EstimatorConfig, FitResult
from latr.core.schedule import DemoSchedule
from latr.core.teacher import Teacher, check_teacher
from latr.core.trigger import Rule, TeachingTrigger

logger = logging.getLogger(__name__)


class LATRError(ValueError):
    """LATR used with an algorithm, space or setting it does not support, or a bad agent file."""


DEMO_LABELS = ("estimator", "hidden")
"""Values of :attr:`LATRConfig.demo_labels`."""


@dataclass(frozen=True, init=False)
class LATRConfig:
    """Parameters LATR adds to the underlying off-policy algorithm.

    Each part keeps its own parameters and defaults: ``trigger`` (k, ir, m, rule, strict),
    ``schedule`` (N_demo_ini, r_d) and ``estimator``. A part's values can also be given by name,
    ``LATRConfig(improve_threshold=10.0)`` being short for
    ``LATRConfig(trigger=TeachingTrigger(improve_threshold=10.0))``; a name changes that value
    of the part given with it (or of the part's defaults). :meth:`with_params` does the same on
    an existing config.

    Attributes:
        trigger: checkTeaching with the interval test (Algorithm 2 and Algorithm 1, line 4;
            paper IV-A: k = m = 5, ir in {0.5, 1, 10}); ``improve_threshold = math.inf`` asks
            at every check, 0 never asks; see :mod:`latr.core.trigger`.
        schedule: N_demo_ini and r_d of Algorithm 3 (not in the paper; this project's choice,
            see ``docs/results/pendulum/sensitivity.md``: with the defaults the extra updates
            last m = 5 episodes after a teaching).
        estimator: the action estimator's hyper-parameters (paper IV-A: 100 ReLU, Adam 1e-3).
        demo_capacity: most demonstration transitions kept (oldest overwritten).
        seed: seed of LATR's own generator (teacher's draws, estimator minibatches, demonstration
            minibatches), separate from the algorithm's generators; None (default): the
            algorithm's ``seed``, so that runs with different seeds draw different teachings.
        demo_updates_in_warmup: make the N_demo demonstration updates of a frame also during
            the learner's warm-up (SB3's first ``learning_starts`` frames, when it makes no
            update from the replay buffer). Algorithm 1 has no warm-up: lines 14-15 run from
            the first frame; the warm-up exists to fill the replay buffer, which demonstration
            updates do not sample. True (default): a teaching stored during the warm-up gets
            its updates; False: they wait for the warm-up's end like the replay updates
            (measured in ``docs/results/pendulum/warmup``).
        demo_labels: how the demonstrations get their actions: ``"estimator"`` (default,
            Algorithm 4: the inverse-dynamics estimate) or ``"hidden"``, an ablation for
            diagnosis that labels them with the teacher's true actions (only for teachers that
            record them in ``Demonstration.hidden_actions``; a person's are unobservable).
        max_requests: a teaching budget: at most this many requests in the whole run (None:
            no limit). Once reached, checkTeaching's wishes are declined (logged).
        max_teaching_seconds: a budget of the teacher's time: no request is made once the
            teachings so far took this many seconds of wall time (a person's minutes; None: no
            limit). A teaching under way is never cut short.
    """

    trigger: TeachingTrigger
    schedule: DemoSchedule
    estimator: EstimatorConfig
    demo_capacity: int
    seed: int | None
    demo_updates_in_warmup: bool
    demo_labels: str
    max_requests: int | None
    max_teaching_seconds: float | None

    def __init__(
        self,
        trigger: TeachingTrigger | None = None,
        schedule: DemoSchedule | None = None,
        estimator: EstimatorConfig | None = None,
        demo_capacity: int = 200_000,
        seed: int | None = None,
        demo_updates_in_warmup: bool = True,
        demo_labels: str = "estimator",
        max_requests: int | None = None,
        max_teaching_seconds: float | None = None,
        *,
        window: int | None = None,
        improve_threshold: float | None = None,
        interval: int | None = None,
        rule: Rule | None = None,
        strict: bool | None = None,
        n_demo_ini: float | None = None,
        decay_ratio: float | None = None,
    ) -> None:
        trig: dict[str, Any] = {"window": window, "improve_threshold": improve_threshold}
        trig.update(interval=interval, rule=rule, strict=strict)
        sched = {"n_demo_ini": n_demo_ini, "decay_ratio": decay_ratio}
        values = {
            "trigger": _with(trigger, TeachingTrigger, trig),
            "schedule": _with(schedule, DemoSchedule, sched),
            "estimator": EstimatorConfig() if estimator is None else estimator,
            "demo_capacity": demo_capacity,
            "seed": seed,
            "demo_updates_in_warmup": demo_updates_in_warmup,
            "demo_labels": demo_labels,
            "max_requests": max_requests,
            "max_teaching_seconds": max_teaching_seconds,
        }
        for name, value in values.items():
            object.__setattr__(self, name, value)
        self.__post_init__()

    def __post_init__(self) -> None:
        for name, cls in (
            ("trigger", TeachingTrigger),
            ("schedule", DemoSchedule),
            ("estimator", EstimatorConfig),
        ):
            if not isinstance(getattr(self, name), cls):
                raise LATRError(f"{name} must be a {cls.__name__}, got {getattr(self, name)!r}")
        if self.demo_capacity < 1:
            raise LATRError(f"demo_capacity must be >= 1, got {self.demo_capacity}")
        if self.max_requests is not None and (
            isinstance(self.max_requests, bool)
            or not isinstance(self.max_requests, int)
            or self.max_requests < 0
        ):
            raise LATRError(f"max_requests must be an int >= 0 or None, got {self.max_requests!r}")
        if self.max_teaching_seconds is not None and not (
            isinstance(self.max_teaching_seconds, int | float)
            and not isinstance(self.max_teaching_seconds, bool)
            and self.max_teaching_seconds >= 0
        ):
            raise LATRError(
                "max_teaching_seconds must be a number >= 0 or None, got "
                f"{self.max_teaching_seconds!r}"
            )
        if self.demo_labels not in DEMO_LABELS:
            raise LATRError(
                f"demo_labels must be one of {', '.join(DEMO_LABELS)}, got {self.demo_labels!r}"
            )

    def with_params(self, **changes: Any) -> LATRConfig:
        """A copy with values changed by name, each in the part that owns it.

        ``window``, ``improve_threshold``, ``interval``, ``rule`` and ``strict`` change
        :attr:`trigger`, ``n_demo_ini`` and ``decay_ratio`` :attr:`schedule`, any other name
        this config itself (``estimator`` as a whole). The parts check their values.

        Raises:
            LATRError: a name no part has (the message lists the valid ones).
        """
        unknown = [n for n in changes if n not in _OWNER and n not in _OWN_FIELDS]
        if unknown:
            valid = sorted({*_OWNER, *_OWN_FIELDS} - {"trigger", "schedule"})
            raise LATRError(
                f"unknown LATR parameter(s) {', '.join(unknown)}; valid: {', '.join(valid)}"
            )
        own = {f.name: getattr(self, f.name) for f in fields(self)}
        return LATRConfig(**{**own, **changes})

    def to_dict(self) -> dict[str, Any]:
        """JSON-able form: the flat layout every agent file and run summary has used.

        The parts' values side by side under their own names (``window``, ``improve_threshold``,
        ..., ``n_demo_ini``, ``decay_ratio``), ``estimator`` as an object; ``inf`` is written
        as the string ``"inf"``.
        """
        flat = {**asdict(self.trigger), **asdict(self.schedule)}
        flat["improve_threshold"] = _encode_float(self.trigger.improve_threshold)
        for f in fields(self):
            if f.name not in ("trigger", "schedule"):
                value = getattr(self, f.name)
                flat[f.name] = asdict(value) if f.name == "estimator" else value
        return {**{k: flat.pop(k) for k in _FILE_ORDER}, **flat}

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> LATRConfig:
        """Inverse of :meth:`to_dict`; a key missing from an older file reads as its default."""
        d = dict(d)
        if "improve_threshold" in d:
            d["improve_threshold"] = float(d["improve_threshold"])
        if "estimator" in d:
            d["estimator"] = EstimatorConfig(**d["estimator"])
        return cls().with_params(**d)


def _encode_float(x: float) -> float | str:
    return "inf" if math.isinf(x) else x


P = TypeVar("P", TeachingTrigger, DemoSchedule)


def _with(part: P | None, cls: type[P], values: dict[str, Any]) -> P:
    """``part`` (default: ``cls()``) with the values that are not None."""
    given = {k: v for k, v in values.items() if v is not None}
    base = cls() if part is None else part
    if not isinstance(base, cls):
        raise LATRError(f"{cls.__name__.lower()} must be a {cls.__name__}, got {base!r}")
    return replace(base, **given) if given else base


_OWNER = {
    **{f.name: "trigger" for f in fields(TeachingTrigger)},
    **{f.name: "schedule" for f in fields(DemoSchedule)},
}
"""Which part of :class:`LATRConfig` owns a parameter given by name."""
_OWN_FIELDS = {f.name for f in fields(LATRConfig)}
_FILE_ORDER = (
    *("window", "improve_threshold", "interval", "rule", "n_demo_ini", "decay_ratio"),
    *("demo_capacity", "estimator", "seed", "strict"),
)
"""The first keys of :meth:`LATRConfig.to_dict`, in the order files have always had them."""


@dataclass(frozen=True)
class EpisodeRecord:
    """One row of the per-episode log.

    Attributes:
        episode: e, 1-based.
        reward: total reward of the episode.
        length: frames.
        success: the env's ``info["is_success"]`` at the episode's end, if it reports one.
        timesteps: frames so far, this episode included.
        requested: whether teaching was requested before this episode (Algorithm 1, line 4).
        taught: whether that request produced a stored teaching (False if it failed).
        n_demo: N_demo of this episode (Algorithm 3, line 2).
        demo_transitions: transitions in the demonstration buffer during the episode.
        estimator_loss: training loss of the estimator at this episode's end.
        estimator_score: held-out accuracy (Discrete) or R^2 (Box) at this episode's end.
        demo_accuracy: Discrete actions: agreement of the demonstration labels with the hidden
            teacher actions, where a source knows them.
        demo_updates: demonstration updates actually made during the episode (N_demo per replay
            update; fewer where updates had not started yet, see
            ``LATRConfig.demo_updates_in_warmup``).
        demo_mse: Box actions: mean squared error of the demonstration labels against the
            hidden teacher actions (in the replay buffer's scaled units), where known.
        demo_clipped: Box actions: fraction of demonstration labels clipped into the action
            bounds at this episode's end.
        demo_return: the return of the teaching stored before this episode (None if none).
    """

    episode: int
    reward: float
    length: int
    success: bool | None
    timesteps: int
    requested: bool
    taught: bool
    n_demo: int
    demo_transitions: int
    estimator_loss: float
    estimator_score: float
    demo_accuracy: float | None
    demo_updates: int = 0
    demo_mse: float | None = None
    demo_clipped: float | None = None
    demo_return: float | None = None


@dataclass(frozen=True)
class TeachingEvent:
    """One teaching request and its outcome (``"stored"`` or ``"failed"``).

    ``seconds``: wall time the teacher took (the person's time; NaN in logs written before it
    was recorded).
    """

    episode: int
    outcome: str
    transitions: int
    demo_return: float
    source: str
    seconds: float = math.nan


class ReplayTransitions(NamedTuple):
    """The learner's replay transitions in insertion order, what Algorithm 4 fits f on.

    Attributes:
        observations: s_t, ``[N, *obs_shape]``.
        next_observations: s_{t+1}, ``[N, *obs_shape]``.
        actions: a_t as the replay buffer stores them, ``[N, *action_shape]``.
    """

    observations: np.ndarray
    next_observations: np.ndarray
    actions: np.ndarray


class Learner(Protocol):
    """What :class:`LATRLoop` needs from the off-policy learner it extends."""

    def replay_transitions(self) -> ReplayTransitions:
        """D_exp's transitions, oldest first (Algorithm 4, line 2)."""
        ...

    def buffer_actions(self, actions: np.ndarray) -> np.ndarray:
        """A teacher's actions ``[T, ...]`` in the replay buffer's representation.

        Return ``actions`` itself where the representations agree (Discrete actions).
        """
        ...

    def log_value(self, key: str, value: float) -> None:
        """Record a value under ``key`` in the learner's logger."""
        ...


class OffPolicyLearner(Learner, Protocol):
    """A learner that also acts, stores and updates: what :func:`run_episode` drives."""

    def act(self, obs: np.ndarray) -> np.ndarray:
        """a_i for s_i, with the learner's exploration (Algorithm 1, line 12)."""
        ...

    def store(
        self,
        obs: np.ndarray,
        action: np.ndarray,
        reward: float,
        next_obs: np.ndarray,
        terminated: bool,
        truncated: bool,
    ) -> None:
        """Append (s_i, a_i, r_i, s_{i+1}) to D_exp (line 13)."""
        ...

    def update(self, n: int, sample: Callable[[int], DemoTransitions] | None = None) -> None:
        """``n`` updates with the learner's own rule.

        From ``sample(batch_size)`` where given (D_demo, line 15), else from D_exp (line 14).
        """
        ...


class LATRLoop:
    """Everything LATR keeps beside the learner, and Algorithm 1's steps over it.

    Args:
        config: LATR's parameters.
        observation_space: the learner's (a Box).
        action_space: the learner's (Discrete or Box).
        teacher: asked on requests; None never teaches.
        seed: the learner's seed, used where ``config.seed`` (and the estimator's) is None;
            None draws a fresh one (recorded in :attr:`seed`).
        bounds: (low, high) of a Box action as the replay buffer stores it (SB3 stores Box
            actions scaled to [-1, 1]); estimates are kept inside. Default: the space's own.
    """

    def __init__(
        self,
        config: LATRConfig,
        observation_space: gym.Space,
        action_space: gym.Space,
        teacher: Teacher | None,
        seed: int | None = None,
        bounds: tuple[np.ndarray, np.ndarray] | None = None,
    ) -> None:
        if not isinstance(observation_space, gym.spaces.Box):
            raise LATRError(f"LATR needs a Box observation space, got {observation_space}")
        if teacher is not None:
            check_teacher(teacher, observation_space, action_space)
        self.config = config
        self.trigger = config.trigger
        self.schedule = config.schedule
        self.teacher = teacher
        self.observation_space = observation_space
        if config.seed is not None:
            seed = config.seed
        elif seed is None:
            seed = int(np.random.SeedSequence().entropy % 2**31)  # type: ignore[operator]
        self.seed = int(seed)
        self.rng = np.random.default_rng(self.seed)
        box = isinstance(action_space, gym.spaces.Box)
        self.estimator = ActionEstimator(
            observation_space, action_space, config.estimator, bounds=bounds, seed=self.seed
        )
        self.action_dtype = np.float32 if box else np.int64
        self.demo_buffer = DemonstrationBuffer(
            config.demo_capacity,
            observation_space.shape,
            self.estimator.action_shape,
            self.action_dtype,
        )
        self.episode = 1  # e of the episode being played
        self.started = False  # whether lines 4-8 ran for this episode
        self.e_prev: int | None = None
        self.n_demo = 0
        self.demo_updates = 0  # demonstration updates made during this episode
        self.requested = False
        self.taught = False
        self.current_return = 0.0
        self.current_length = 0
        self.episode_rewards: list[float] = []
        self.history: list[EpisodeRecord] = []
        self.events: list[TeachingEvent] = []
        self.last_fit = FitResult(math.nan, math.nan, 0)
        self.pending_end: dict[str, Any] | None = None  # info of an episode not yet closed
        self.last_episode: int | None = None  # no teaching is asked for episodes past this
        self.budget_warned = False  # the teaching budget's warning was given

    # ---- counters ------------------------------------------------------------------------
    @property
    def n_requests(self) -> int:
        """Teaching requests so far."""
        return len(self.events)

    @property
    def n_taught(self) -> int:
        """Teachings stored so far (requests minus failed teachings)."""
        return sum(ev.outcome == "stored" for ev in self.events)

    @property
    def teaching_seconds(self) -> float:
        """Wall time the teachings so far took (events without a time count as 0)."""
        return float(sum(ev.seconds for ev in self.events if math.isfinite(ev.seconds)))

    def budget_text(self) -> str:
        """The budget and what of it is spent, for messages."""
        c = self.config
        parts = []
        if c.max_requests is not None:
            parts.append(f"{self.n_requests} of {c.max_requests} requests")
        if c.max_teaching_seconds is not None:
            parts.append(f"{self.teaching_seconds:.1f} of {c.max_teaching_seconds:g} s")
        return ", ".join(parts) or "no budget"

    def within_budget(self) -> bool:
        """Whether the teaching budget (``max_requests``, ``max_teaching_seconds``) allows one."""
        c = self.config
        if c.max_requests is not None and self.n_requests >= c.max_requests:
            return False
        return c.max_teaching_seconds is None or self.teaching_seconds < c.max_teaching_seconds

    # ---- Algorithm 1, lines 4-8 ----------------------------------------------------------
    def start_episode(self, learner: Learner) -> None:
        """Before episode e's first frame: checkTeaching every m-th episode, teach, N_demo."""
        e = self.episode
        self.started = True
        self.demo_updates = 0
        self.requested = self.taught = False
        wants = self.teacher is not None and self.trigger.should_request(self.episode_rewards, e)
        if wants and not self.within_budget():
            wants = False
            learner.log_value("teaching/budget_declined", 1)
            if not self.budget_warned:
                self.budget_warned = True
                logger.warning(
                    "episode %d: the teaching budget is spent (%s); no more requests",
                    e,
                    self.budget_text(),
                )
        if wants:
            assert self.teacher is not None
            self.requested = True  # line 5: request teaching
            t0 = time.perf_counter()
            demo = self.teacher.demonstrate(self.rng)  # line 6: observe the demonstration
            seconds = time.perf_counter() - t0
            if demo is None:  # "teaching failed": nothing is stored (paper IV-B-2)
                self.events.append(TeachingEvent(e, "failed", 0, math.nan, "", seconds))
            else:
                demo.check_space(self.observation_space)
                if self.config.demo_labels == "hidden" and demo.hidden_actions is None:
                    raise LATRError(
                        "demo_labels='hidden' labels demonstrations with the teacher's true "
                        f"actions, but this teacher ({demo.source or 'unnamed'}) records none; "
                        "use demo_labels='estimator'"
                    )
                if demo.hidden_actions is not None:  # scored in the buffer's units
                    units = learner.buffer_actions(demo.hidden_actions)
                    if units is not demo.hidden_actions:
                        demo = replace(demo, hidden_actions=units)
                self.demo_buffer.add(demo)  # line 7
                self.label_demonstrations()
                self.e_prev = e  # line 8
                self.taught = True
                self.events.append(
                    TeachingEvent(e, "stored", len(demo), demo.episode_return, demo.source, seconds)
                )
        # Algorithm 3, line 2: N_demo for the frames of episode e
        self.n_demo = self.schedule.n_demo(e, self.e_prev)

    # ---- Algorithm 1, line 15 (Algorithm 3, lines 3-7) -----------------------------------
    def demo_updates_due(self, replay_updates: int = 1) -> int:
        """Updates from D_demo due after ``replay_updates`` updates from D_exp: N_demo each.

        0 while N_demo < 1 or D_demo is empty or not yet labelled.
        """
        n = self.n_demo * replay_updates
        if n < 1 or not self.demo_buffer.labelled or len(self.demo_buffer) == 0:
            return 0
        return n

    def sample_demo(self, batch_size: int) -> DemoTransitions:
        """A minibatch of D_demo drawn with LATR's generator (Algorithm 3, line 5)."""
        return self.demo_buffer.sample(batch_size, self.rng)

    def sample_demo_n_step(
        self, batch_size: int, n_steps: int, gamma: float
    ) -> tuple[DemoTransitions, np.ndarray]:
        """:meth:`sample_demo`'s rows (the same draw) with ``n_steps``-step returns.

        For a learner whose replay updates use n-step returns: its updates from D_demo then
        use them too, over each demonstration's frames
        (:meth:`~latr.core.demo_buffer.DemonstrationBuffer.get_n_step`); returns the batch and
        each row's discount.
        """
        rows = self.demo_buffer.sample_rows(batch_size, self.rng)
        return self.demo_buffer.get_n_step(rows, n_steps, gamma)

    def count_demo_updates(self, n: int) -> None:
        """Record ``n`` demonstration updates made in this episode."""
        self.demo_updates += n

    # ---- per frame -----------------------------------------------------------------------
    def observe(self, reward: float, done: bool, info: dict[str, Any]) -> None:
        """After each frame: the episode's return and length; an ending episode is held open.

        Lines 17 and 4-8 wait until the frame's updates (lines 14-15) are done, so that every
        frame of episode e is trained with N_demo(e): call :meth:`flush` after them.
        """
        self.current_return += float(reward)
        self.current_length += 1
        if done:
            self.pending_end = dict(info)

    def flush(self, learner: Learner, timesteps: int) -> EpisodeRecord | None:
        """Close the episode that ended (:meth:`end_episode`), if one is held open."""
        info = self.pending_end
        if info is None:
            return None
        self.pending_end = None
        return self.end_episode(learner, info, timesteps)

    # ---- Algorithm 1, line 17 (Algorithm 4) ----------------------------------------------
    def end_episode(self, learner: Learner, info: dict[str, Any], timesteps: int) -> EpisodeRecord:
        """After episode e's last update: fit f on D_exp, relabel D_demo, log, start e + 1.

        Args:
            learner: the learner (its replay transitions and logger).
            info: the environment's ``info`` at the episode's last frame.
            timesteps: frames so far, this episode included.
        """
        self.episode_rewards.append(self.current_return)
        self.last_fit = self.fit_estimator(learner.replay_transitions())  # Alg. 4, line 2
        buffer = self.demo_buffer
        self.label_demonstrations()  # Alg. 4, lines 3-4
        success = info.get("is_success")
        box = not self.estimator.discrete
        record = EpisodeRecord(
            episode=self.episode,
            reward=self.current_return,
            length=self.current_length,
            success=None if success is None else bool(success),
            timesteps=timesteps,
            requested=self.requested,
            taught=self.taught,
            n_demo=self.n_demo,
            demo_transitions=len(buffer),
            estimator_loss=self.last_fit.loss,
            estimator_score=self.last_fit.score,
            demo_accuracy=buffer.label_accuracy(),
            demo_updates=self.demo_updates,
            demo_mse=buffer.label_mse(),
            demo_clipped=buffer.clipped_fraction if box and len(buffer) else None,
            demo_return=self.events[-1].demo_return if self.taught else None,
        )
        self.history.append(record)
        self.current_return, self.current_length = 0.0, 0
        self.episode += 1
        self.started = False
        if self.last_episode is None or self.episode <= self.last_episode:
            self.start_episode(learner)
        self.log_episode(learner, record)
        return record

    def fit_estimator(self, replay: ReplayTransitions) -> FitResult:
        """Algorithm 4, line 2: train f on random minibatches of the replay transitions."""
        return self.estimator.fit(
            replay.observations, replay.next_observations, replay.actions, self.rng
        )

    def label_demonstrations(self) -> None:
        """Algorithm 4, lines 3-4 (or the ``demo_labels="hidden"`` ablation)."""
        if self.config.demo_labels == "hidden":
            self.demo_buffer.label_with_hidden()
        else:
            self.demo_buffer.relabel(self.estimator)

    def log_episode(self, learner: Learner, rec: EpisodeRecord) -> None:
        """The episode's ``rollout/``, ``teaching/`` and ``estimator/`` values."""
        log = learner.log_value
        log("rollout/episode_reward", rec.reward)
        log("teaching/requests", self.n_requests)
        log("teaching/taught", self.n_taught)
        log("teaching/failed", self.n_requests - self.n_taught)
        log("teaching/n_demo", rec.n_demo)
        log("teaching/demo_updates", rec.demo_updates)
        log("teaching/demo_transitions", len(self.demo_buffer))
        key = "estimator/accuracy" if self.estimator.discrete else "estimator/r2"
        log(key, rec.estimator_score)
        log("estimator/loss", rec.estimator_loss)
        if rec.demo_accuracy is not None:
            log("estimator/demo_accuracy", rec.demo_accuracy)
        if rec.demo_mse is not None:
            log("estimator/demo_mse", rec.demo_mse)
        if rec.demo_clipped is not None:
            log("estimator/demo_clipped", rec.demo_clipped)


def run_episode(
    loop: LATRLoop, env: gym.Env, learner: OffPolicyLearner, seed: int | None = None
) -> EpisodeRecord:
    """Algorithm 1 for one episode over a learner that acts, stores and updates itself.

    Lines 4-8 run first if the episode has not started yet (:meth:`LATRLoop.start_episode`);
    each frame makes one update from D_exp and N_demo from D_demo; line 17 closes the episode.

    Args:
        loop: LATR's state.
        env: the environment (reset here, with ``seed`` where given).
        learner: the off-policy learner.
        seed: the environment's reset seed.

    Returns:
        The episode's log row.
    """
    if not loop.started:
        loop.start_episode(learner)  # lines 4-9
    obs, _ = env.reset(seed=seed)  # line 10
    steps = sum(rec.length for rec in loop.history)
    while True:  # line 11
        action = learner.act(obs)
        next_obs, reward, terminated, truncated, info = env.step(action)  # line 12
        learner.store(obs, action, float(reward), next_obs, terminated, truncated)  # line 13
        learner.update(1)  # line 14
        n = loop.demo_updates_due(1)  # line 15
        if n:
            learner.update(n, loop.sample_demo)
            loop.count_demo_updates(n)
        steps += 1
        done = terminated or truncated
        loop.observe(float(reward), done, dict(info))
        if done:
            break
        obs = next_obs
    record = loop.flush(learner, steps)  # line 17
    assert record is not None
    return record
