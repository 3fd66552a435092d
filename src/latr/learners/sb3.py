"""LATR over Stable-Baselines3 off-policy algorithms (paper III, Algorithm 1).

:func:`latr_class` turns any SB3 :class:`~stable_baselines3.common.off_policy_algorithm.
OffPolicyAlgorithm` that learns from a replay buffer (DQN, QR-DQN, DDPG, TD3, SAC) into its LATR
version; :data:`LATRDQN` is the one the paper uses. SB3's own loop (``learn``) still runs the
episodes; LATR adds three hooks to it:

- at the start of episode e (Algorithm 1, lines 4-8): every m-th episode ``checkTeaching``; on a
  request the teacher is asked for one teaching, whose state transitions go to the
  demonstration buffer (a failed teaching, ``None``, stores nothing) and e_prev <- e;
- every frame (lines 14-15): after the algorithm's own ``train(gradient_steps)`` from the replay
  buffer, ``N_demo * gradient_steps`` more updates with the *same* ``train`` sampled from the
  demonstration buffer. With DQN's ``train_freq=1, gradient_steps=1`` that is the paper's
  1 + N_demo updates per frame; other settings keep the ratio of N_demo demonstration updates per
  replay update;
- at the end of every episode (line 17, Algorithm 4): the action estimator is trained on random
  minibatches of the replay buffer and relabels every demonstration transition.

Choices the paper leaves open, all documented in :class:`LATRConfig`:

- a new teaching is labelled as soon as it is stored, with the estimator trained at the end of
  the previous episode, so that the teaching episode (when N_demo is highest) can use it;
- ``checkTeaching`` reads the totals of the learner's own finished episodes (teachings are not
  episodes of the learner and add no reward to that list).

Without a teacher nothing is ever stored in the demonstration buffer, no demonstration update is
made, and the estimator draws only from its own generators: the run is identical to the plain
SB3 algorithm with the same seed (tested).

Logged keys (SB3 logger, TensorBoard included): ``teaching/requests`` (requests so far),
``teaching/taught`` (teachings stored so far), ``teaching/failed``, ``teaching/n_demo`` (N_demo of
the current episode), ``teaching/demo_transitions``, ``estimator/accuracy`` (Discrete) or
``estimator/r2`` (Box) on held-out replay transitions, ``estimator/loss``,
``estimator/demo_accuracy`` (against the teacher's hidden actions, where a source knows them),
``train/demo_loss`` (the loss of the demonstration updates, where the algorithm logs
``train/loss``), ``rollout/episode_reward``.
"""

from __future__ import annotations

import io
import logging
import math
import shutil
import tempfile
import time
import warnings
import zipfile
from collections.abc import Callable
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import torch
from stable_baselines3 import DDPG, DQN, SAC, TD3
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.callbacks import BaseCallback, CallbackList, ProgressBarCallback
from stable_baselines3.common.off_policy_algorithm import OffPolicyAlgorithm
from stable_baselines3.common.type_aliases import (
    ReplayBufferSamples,
    TrainFreq,
    TrainFrequencyUnit,
)
from stable_baselines3.common.vec_env import VecNormalize

from latr.core.atomic import write_bytes_atomic
from latr.core.demo_buffer import DemonstrationBuffer
from latr.core.estimator import ActionEstimator, EstimatorConfig, EstimatorError, FitResult
from latr.core.schedule import DemoSchedule
from latr.core.teacher import Demonstration, Teacher, TeachingError, check_teacher
from latr.core.trigger import Rule, TeachingTrigger
from latr.learners import serialization
from latr.learners.errors import LATRError

logger = logging.getLogger(__name__)

__all__ = ["LATRError"]  # re-exported: raised by every learner module


DEMO_LABELS = ("estimator", "hidden")
"""Values of :attr:`LATRConfig.demo_labels`."""


@dataclass(frozen=True)
class LATRConfig:
    """Parameters LATR adds to the underlying off-policy algorithm.

    Attributes:
        window: k of checkTeaching (paper IV-A: 5).
        improve_threshold: ir (paper IV-A: 0.5, 1.0, 10.0); ``math.inf`` asks at every check,
            0 never asks.
        interval: m, check every m-th episode (paper IV-A: 5).
        rule: ``"paper"`` (R_{k;0}/R_{2k;k} <= ir) or ``"sign_aware"``; see
            :mod:`latr.core.trigger`.
        n_demo_ini: N_demo_ini of Algorithm 3 (not in the paper; this project's choice, see
            ``docs/results/pendulum/sensitivity.md``).
        decay_ratio: r_d of Algorithm 3 (not in the paper; with the defaults the extra updates
            last m = 5 episodes after a teaching).
        demo_capacity: most demonstration transitions kept (oldest overwritten).
        estimator: the action estimator's hyper-parameters (paper IV-A: 100 ReLU, Adam 1e-3).
        seed: seed of LATR's own generator (teacher's draws, estimator minibatches, demonstration
            minibatches), separate from the algorithm's generators; None (default): the
            algorithm's ``seed``, so that runs with different seeds draw different teachings.
        strict: checkTeaching requests when the ratio is < ir instead of the paper's <= ir (a
            tie then counts as improved); see :mod:`latr.core.trigger`.
        demo_updates_in_warmup: make the N_demo demonstration updates of a frame also during
            SB3's warm-up (the first ``learning_starts`` frames, when SB3 makes no update from
            the replay buffer). Algorithm 1 has no warm-up: lines 14-15 run from the first
            frame; the warm-up exists to fill the replay buffer, which demonstration updates do
            not sample. True (default): a teaching stored during the warm-up gets its updates;
            False: they wait for ``learning_starts`` like the replay updates (measured in
            ``docs/results/pendulum/warmup``).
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

    window: int = 5
    improve_threshold: float = 1.0
    interval: int = 5
    rule: Rule = "paper"
    n_demo_ini: float = 10.0
    decay_ratio: float = 2.0
    demo_capacity: int = 200_000
    estimator: EstimatorConfig = field(default_factory=EstimatorConfig)
    seed: int | None = None
    strict: bool = False
    demo_updates_in_warmup: bool = True
    demo_labels: str = "estimator"
    max_requests: int | None = None
    max_teaching_seconds: float | None = None

    def __post_init__(self) -> None:
        self.trigger()  # validates k, ir, m, rule
        self.schedule()  # validates N_demo_ini, r_d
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

    def trigger(self) -> TeachingTrigger:
        """The checkTeaching of these parameters."""
        return TeachingTrigger(
            self.window, self.improve_threshold, self.interval, self.rule, self.strict
        )

    def schedule(self) -> DemoSchedule:
        """The N_demo schedule of these parameters."""
        return DemoSchedule(self.n_demo_ini, self.decay_ratio)

    def to_dict(self) -> dict[str, Any]:
        """JSON-able form (``inf`` written as the string ``"inf"``)."""
        d = asdict(self)
        d["improve_threshold"] = _encode_float(self.improve_threshold)
        return d

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> LATRConfig:
        """Inverse of :meth:`to_dict`."""
        d = dict(d)
        d["improve_threshold"] = float(d["improve_threshold"])
        d["estimator"] = EstimatorConfig(**d["estimator"])
        return cls(**d)


def _encode_float(x: float) -> float | str:
    return "inf" if math.isinf(x) else x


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


STATE_FILES = ("latr_state.json", "estimator.pt", "demo_buffer.npz")
"""The files (or archive members) of LATR's state beside the SB3 model."""


class LATRState:
    """Everything LATR keeps beside the algorithm: counters, demonstration buffer, estimator.

    Args:
        config: LATR's parameters.
        observation_space: the learner's (a Box).
        action_space: the learner's (Discrete or Box).
        teacher: asked on requests; None never teaches.
        seed: the algorithm's seed, used where ``config.seed`` (and the estimator's) is None;
            None draws a fresh one (recorded in :attr:`seed`).
    """

    def __init__(
        self,
        config: LATRConfig,
        observation_space: gym.Space,
        action_space: gym.Space,
        teacher: Teacher | None,
        seed: int | None = None,
    ) -> None:
        if not isinstance(observation_space, gym.spaces.Box):
            raise LATRError(f"LATR needs a Box observation space, got {observation_space}")
        if teacher is not None:
            check_teacher(teacher, observation_space, action_space)
        self.config = config
        self.trigger = config.trigger()
        self.schedule = config.schedule()
        self.teacher = teacher
        if config.seed is not None:
            seed = config.seed
        elif seed is None:
            seed = int(np.random.SeedSequence().entropy % 2**31)  # type: ignore[operator]
        self.seed = int(seed)
        self.rng = np.random.default_rng(self.seed)
        # SB3 stores Box actions scaled to [-1, 1]: estimates are kept inside those bounds.
        box = isinstance(action_space, gym.spaces.Box)
        ones = np.ones(getattr(action_space, "shape", None) or (), dtype=np.float32)
        bounds = (-ones, ones) if box else None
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

    @property
    def n_requests(self) -> int:
        """Teaching requests so far."""
        return len(self.events)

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

    @property
    def n_taught(self) -> int:
        """Teachings stored so far (requests minus failed teachings)."""
        return sum(ev.outcome == "stored" for ev in self.events)

    # ---- persistence: data-only files ----------------------------------------------------
    _COUNTERS = (
        "episode",
        "started",
        "e_prev",
        "n_demo",
        "demo_updates",
        "requested",
        "taught",
        "current_return",
        "current_length",
    )

    def files(self) -> dict[str, bytes]:
        """The state as the bytes of :data:`STATE_FILES`: JSON, weights-only tensors, npz."""
        state = {name: getattr(self, name) for name in self._COUNTERS}
        state.update(
            format=STATE_FORMAT,
            config=self.config.to_dict(),
            seed=self.seed,
            episode_rewards=self.episode_rewards,
            history=[asdict(h) for h in self.history],
            events=[asdict(ev) for ev in self.events],
            rng=self.rng.bit_generator.state,
        )
        return {
            "latr_state.json": serialization.to_json(state),
            "estimator.pt": serialization.torch_bytes(self.estimator.state_dict()),
            "demo_buffer.npz": serialization.npz_bytes(self.demo_buffer.arrays()),
        }

    def restore(self, files: dict[str, bytes], where: Callable[[str], str], hint: str) -> None:
        """Restore what :meth:`files` wrote; every inconsistency is one :class:`LATRError`.

        Args:
            files: the bytes of :data:`STATE_FILES`.
            where: a file's name -> how to name it in messages.
            hint: what the user should do, appended to every error.
        """
        name = where("latr_state.json")
        s = serialization.read_json(files["latr_state.json"], name, hint)
        if s.get("format") != STATE_FORMAT:
            raise LATRError(f"{name} has format {s.get('format')!r}, not {STATE_FORMAT}; {hint}")
        try:  # through from_dict: a state saved before a field existed reads as its default
            saved = LATRConfig.from_dict(s["config"])
        except (KeyError, TypeError, ValueError, LATRError) as err:
            raise LATRError(f"{name}: its config is malformed ({err}); {hint}") from err
        if saved != self.config:
            raise LATRError(f"{name}: its config differs from latr.json's; {hint}")
        try:
            for key in self._COUNTERS:
                setattr(self, key, s[key])
            if not (isinstance(self.episode, int) and self.episode >= 1):
                raise ValueError(f"episode {self.episode!r}")
            self.current_return = float(s["current_return"])
            self.episode_rewards = [float(r) for r in s["episode_rewards"]]
            self.history = [EpisodeRecord(**h) for h in s["history"]]
            self.events = [TeachingEvent(**ev) for ev in s["events"]]
            if len(self.history) != self.episode - 1 or len(self.episode_rewards) != len(
                self.history
            ):
                raise ValueError(
                    f"{len(self.history)} episodes logged, {len(self.episode_rewards)} rewards, "
                    f"but episode {self.episode} is next"
                )
            if int(s["seed"]) != self.seed:
                raise ValueError(f"seed {s['seed']!r}, latr.json says {self.seed}")
            self.rng.bit_generator.state = s["rng"]
        except (KeyError, TypeError, ValueError) as err:
            raise LATRError(f"{name} is malformed ({type(err).__name__}: {err}); {hint}") from err
        name = where("estimator.pt")
        state = serialization.load_torch(files["estimator.pt"], name, hint)
        try:
            self.estimator.load_state_dict(state)
        except (EstimatorError, KeyError, TypeError, ValueError) as err:
            raise LATRError(f"{name} does not fit this agent ({err}); {hint}") from err
        name = where("demo_buffer.npz")
        arrays = serialization.load_npz(files["demo_buffer.npz"], name, hint)
        try:
            self.demo_buffer = DemonstrationBuffer.from_arrays(
                arrays,
                name,
                obs_shape=self.demo_buffer.obs_shape,
                action_shape=self.demo_buffer.action_shape,
                action_dtype=self.action_dtype,
                max_capacity=self.config.demo_capacity,
            )
        except TeachingError as err:
            raise LATRError(f"{err}; {hint}") from err


STATE_FORMAT = 2
"""Version of ``latr_state.json`` (1 was a pickle, ``latr_state.pt``, no longer read)."""


class _DemoSampler:
    """Lets the algorithm's ``train`` sample the demonstration buffer like its replay buffer."""

    def __init__(self, state: LATRState, device: torch.device) -> None:
        self.state = state
        self.device = device

    def sample(self, batch_size: int, env: VecNormalize | None = None) -> ReplayBufferSamples:
        b = self.state.demo_buffer.sample(batch_size, self.state.rng)
        obs, next_obs, rewards = b.observations, b.next_observations, b.rewards
        if env is not None:
            obs = np.asarray(env.normalize_obs(obs))
            next_obs = np.asarray(env.normalize_obs(next_obs))
            rewards = env.normalize_reward(rewards).astype(np.float32)

        def t(x: np.ndarray) -> torch.Tensor:
            return torch.as_tensor(x, device=self.device)

        return ReplayBufferSamples(
            observations=t(obs),
            actions=t(b.actions),
            next_observations=t(next_obs),
            # no bootstrapping only at a real terminal state; time-outs bootstrap as in SB3
            dones=t(b.terminated.reshape(-1, 1)),
            rewards=t(rewards.reshape(-1, 1)),
        )


class LATRMixin(OffPolicyAlgorithm):
    """Adds LATR's hooks to an SB3 off-policy algorithm; combine with :func:`latr_class`.

    Extra constructor arguments: ``latr_config`` (:class:`LATRConfig`) and ``teacher``
    (a :class:`latr.core.teacher.Teacher`, or None for the plain algorithm's behaviour).
    """

    latr: LATRState

    def __init__(
        self,
        *args: Any,
        latr_config: LATRConfig | None = None,
        teacher: Teacher | None = None,
        **kwargs: Any,
    ) -> None:
        self._latr_config = latr_config or LATRConfig()
        self._latr_teacher = teacher
        super().__init__(*args, **kwargs)

    def _setup_model(self) -> None:
        super()._setup_model()
        if self.n_envs != 1:
            raise LATRError(
                f"LATR runs its episodes one after another: n_envs must be 1, got {self.n_envs}"
            )
        if getattr(self.replay_buffer, "optimize_memory_usage", False):
            raise LATRError("LATR needs next observations stored: set optimize_memory_usage=False")
        self.latr = LATRState(
            self._latr_config,
            self.observation_space,
            self.action_space,
            self._latr_teacher,
            seed=self.seed,
        )

    def _excluded_save_params(self) -> list[str]:
        return [*super()._excluded_save_params(), "latr", "_latr_config", "_latr_teacher"]

    @property
    def teacher(self) -> Teacher | None:
        """The teacher asked on requests (None: never taught)."""
        return self.latr.teacher

    @teacher.setter
    def teacher(self, teacher: Teacher | None) -> None:
        if teacher is not None:
            check_teacher(teacher, self.observation_space, self.action_space)
        self.latr.teacher = teacher

    # ---- Algorithm 1, lines 14-15 --------------------------------------------------------
    def train(self, gradient_steps: int, batch_size: int = 100) -> None:
        """The algorithm's update from D_exp, then N_demo updates per step from D_demo."""
        super().train(gradient_steps=gradient_steps, batch_size=batch_size)
        self._train_from_demo(gradient_steps, batch_size)
        self._flush_episode_end()

    def _on_step(self) -> None:
        """After each frame: during SB3's warm-up, the frame's demonstration updates.

        SB3 makes no update while ``num_timesteps <= learning_starts``; Algorithm 1 has no
        warm-up, so LATR makes the N_demo demonstration updates of such a frame here (unless
        ``LATRConfig.demo_updates_in_warmup`` is False), at the frames where SB3 would train.
        """
        super()._on_step()
        freq = self.train_freq
        if (
            self.latr.config.demo_updates_in_warmup
            and self.num_timesteps <= self.learning_starts
            and isinstance(freq, TrainFreq)
            and freq.unit == TrainFrequencyUnit.STEP
            and self.num_timesteps % freq.frequency == 0
        ):
            steps = self.gradient_steps if self.gradient_steps >= 0 else freq.frequency
            self._train_from_demo(steps, self.batch_size)

    def _train_from_demo(self, gradient_steps: int, batch_size: int) -> None:
        """Algorithm 3: N_demo updates per replay update, sampled from D_demo."""
        latr = self.latr
        n = latr.n_demo * gradient_steps
        if n < 1 or not latr.demo_buffer.labelled or len(latr.demo_buffer) == 0:
            return
        values = self.logger.name_to_value
        own = {k: values[k] for k in ("train/loss", "train/n_updates") if k in values}
        replay = self.replay_buffer
        self.replay_buffer = _DemoSampler(latr, self.device)  # type: ignore[assignment]
        try:
            super().train(gradient_steps=n, batch_size=batch_size)
        finally:
            self.replay_buffer = replay
        latr.demo_updates += n
        if "train/loss" in values:
            self.logger.record("train/demo_loss", values["train/loss"])
        for k, v in own.items():
            self.logger.record(k, v)

    # ---- per frame: episode bookkeeping --------------------------------------------------
    def _store_transition(
        self,
        replay_buffer: Any,
        buffer_action: np.ndarray,
        new_obs: Any,
        reward: np.ndarray,
        dones: np.ndarray,
        infos: list[dict[str, Any]],
    ) -> None:
        if self._vec_normalize_env is not None:
            reward = self._vec_normalize_env.get_original_reward()
        super()._store_transition(replay_buffer, buffer_action, new_obs, reward, dones, infos)
        latr = self.latr
        latr.current_return += float(reward[0])
        latr.current_length += 1
        if dones[0]:
            # Lines 17 and 4-8 wait until this frame's updates (lines 14-15) are done, so that
            # every frame of episode e is trained with N_demo(e).
            latr.pending_end = dict(infos[0])

    def _sample_action(self, *args: Any, **kwargs: Any) -> tuple[np.ndarray, np.ndarray]:
        self._flush_episode_end()  # when no update ran since the episode ended
        return super()._sample_action(*args, **kwargs)

    def learn(
        self,
        total_timesteps: int,
        callback: Any = None,
        log_interval: int = 4,
        tb_log_name: str = "run",
        reset_num_timesteps: bool = True,
        progress_bar: bool = False,
    ) -> Any:
        """SB3's ``learn``, with LATR's episode start (lines 4-8) before the first frame.

        A call that resets the environment (``reset_num_timesteps=True``, or after loading)
        while an episode was under way drops that episode's partial frames from LATR's log (a
        warning says so). An episode that ended on the last step is closed before returning.
        """
        latr = self.latr
        if (reset_num_timesteps or self._last_obs is None) and latr.current_length:
            warnings.warn(
                f"episode {latr.episode} was cut after {latr.current_length} frames by a reset "
                "of the environment; LATR drops those frames from its log",
                stacklevel=2,
            )
            latr.current_return, latr.current_length = 0.0, 0
        if not latr.started:
            self._start_episode()
        try:
            return super().learn(
                total_timesteps,
                callback=callback,
                log_interval=log_interval,
                tb_log_name=tb_log_name,
                reset_num_timesteps=reset_num_timesteps,
                progress_bar=progress_bar,
            )
        finally:
            self._flush_episode_end()

    def _flush_episode_end(self) -> None:
        info = self.latr.pending_end
        if info is not None:
            self.latr.pending_end = None
            self._end_episode(info)

    def _end_episode(self, info: dict[str, Any]) -> None:
        latr = self.latr
        latr.episode_rewards.append(latr.current_return)
        # Algorithm 1, line 17 = Algorithm 4: fit f on D_exp, relabel D_demo.
        latr.last_fit = self._fit_estimator()
        buffer = latr.demo_buffer
        self._label_demonstrations()
        success = info.get("is_success")
        box = not latr.estimator.discrete
        record = EpisodeRecord(
            episode=latr.episode,
            reward=latr.current_return,
            length=latr.current_length,
            success=None if success is None else bool(success),
            timesteps=self.num_timesteps,
            requested=latr.requested,
            taught=latr.taught,
            n_demo=latr.n_demo,
            demo_transitions=len(buffer),
            estimator_loss=latr.last_fit.loss,
            estimator_score=latr.last_fit.score,
            demo_accuracy=buffer.label_accuracy(),
            demo_updates=latr.demo_updates,
            demo_mse=buffer.label_mse(),
            demo_clipped=buffer.clipped_fraction if box and len(buffer) else None,
            demo_return=latr.events[-1].demo_return if latr.taught else None,
        )
        latr.history.append(record)
        latr.current_return, latr.current_length = 0.0, 0
        latr.episode += 1
        latr.started = False
        if latr.last_episode is None or latr.episode <= latr.last_episode:
            self._start_episode()
        self._log_episode(record)

    def _label_demonstrations(self) -> None:
        """Algorithm 4, lines 3-4 (or the ``demo_labels="hidden"`` ablation)."""
        latr = self.latr
        if latr.config.demo_labels == "hidden":
            latr.demo_buffer.label_with_hidden()
        else:
            latr.demo_buffer.relabel(latr.estimator)

    def _fit_estimator(self) -> FitResult:
        rb = self.replay_buffer
        assert rb is not None
        # Rows in insertion order, so that the held-out rows stay the same as the buffer grows;
        # views while the ring has not wrapped, a reordered copy after.
        rows: slice | np.ndarray = slice(0, rb.pos)
        if rb.full:
            rows = (rb.pos + np.arange(rb.buffer_size)) % rb.buffer_size
        return self.latr.estimator.fit(
            rb.observations[rows, 0],
            rb.next_observations[rows, 0],
            rb.actions[rows, 0],
            self.latr.rng,
        )

    # ---- Algorithm 1, lines 4-8 ----------------------------------------------------------
    def _start_episode(self) -> None:
        latr = self.latr
        e = latr.episode
        latr.started = True
        latr.demo_updates = 0
        latr.requested = latr.taught = False
        wants = latr.teacher is not None and latr.trigger.should_request(latr.episode_rewards, e)
        if wants and not self._within_budget():
            wants = False
            self.logger.record("teaching/budget_declined", 1)
            if not latr.budget_warned:
                latr.budget_warned = True
                logger.warning(
                    "episode %d: the teaching budget is spent (%s); no more requests",
                    e,
                    latr.budget_text(),
                )
        if wants:
            assert latr.teacher is not None
            latr.requested = True
            t0 = time.perf_counter()
            demo = latr.teacher.demonstrate(latr.rng)
            seconds = time.perf_counter() - t0
            if demo is None:  # "teaching failed": nothing is stored (paper IV-B-2)
                latr.events.append(TeachingEvent(e, "failed", 0, math.nan, "", seconds))
            else:
                demo.check_space(self.observation_space)
                if latr.config.demo_labels == "hidden" and demo.hidden_actions is None:
                    raise LATRError(
                        "demo_labels='hidden' labels demonstrations with the teacher's true "
                        f"actions, but this teacher ({demo.source or 'unnamed'}) records none; "
                        "use demo_labels='estimator'"
                    )
                latr.demo_buffer.add(self._in_buffer_units(demo))
                self._label_demonstrations()
                latr.e_prev = e
                latr.taught = True
                latr.events.append(
                    TeachingEvent(e, "stored", len(demo), demo.episode_return, demo.source, seconds)
                )
        # Algorithm 3, line 2: N_demo for the frames of episode e
        latr.n_demo = latr.schedule.n_demo(e, latr.e_prev)

    def _within_budget(self) -> bool:
        """Whether the teaching budget (``max_requests``, ``max_teaching_seconds``) allows one."""
        latr, c = self.latr, self.latr.config
        if c.max_requests is not None and latr.n_requests >= c.max_requests:
            return False
        return c.max_teaching_seconds is None or latr.teaching_seconds < c.max_teaching_seconds

    def _in_buffer_units(self, demo: Demonstration) -> Demonstration:
        """Box actions: the teacher's hidden actions as SB3 stores actions.

        Clipped into the action space (what an env that bounds its actions executes), then
        scaled to [-1, 1], so that ``demo_mse`` compares like with like.
        """
        space = self.action_space
        if demo.hidden_actions is None or not isinstance(space, gym.spaces.Box):
            return demo
        actions = np.asarray(demo.hidden_actions, np.float32).reshape(-1, *space.shape)
        actions = np.clip(actions, space.low, space.high)
        return replace(demo, hidden_actions=self.policy.scale_action(actions))

    def _log_episode(self, rec: EpisodeRecord) -> None:
        latr = self.latr
        log = self.logger.record
        log("rollout/episode_reward", rec.reward)
        log("teaching/requests", latr.n_requests)
        log("teaching/taught", latr.n_taught)
        log("teaching/failed", latr.n_requests - latr.n_taught)
        log("teaching/n_demo", rec.n_demo)
        log("teaching/demo_updates", rec.demo_updates)
        log("teaching/demo_transitions", len(latr.demo_buffer))
        key = "estimator/accuracy" if latr.estimator.discrete else "estimator/r2"
        log(key, rec.estimator_score)
        log("estimator/loss", rec.estimator_loss)
        if rec.demo_accuracy is not None:
            log("estimator/demo_accuracy", rec.demo_accuracy)
        if rec.demo_mse is not None:
            log("estimator/demo_mse", rec.demo_mse)
        if rec.demo_clipped is not None:
            log("estimator/demo_clipped", rec.demo_clipped)

    # ---- SB3's own save / load, data only ------------------------------------------------
    def save(
        self,
        path: str | Path | io.BufferedIOBase,
        exclude: Any = None,
        include: Any = None,
    ) -> None:
        """SB3's ``save``, with LATR's state added to the archive.

        Config, counters, estimator and demonstration buffer become data-only members
        ``latr/...``; :meth:`load` reads them back.

        The replay buffer is saved apart, as in SB3: :meth:`save_replay_buffer`.
        """
        if exclude is not None or include is not None:
            raise LATRError("LATR's save takes no exclude/include: the archive must be complete")
        data = serialization.sb3_zip_bytes(self)
        out = io.BytesIO(data)
        with zipfile.ZipFile(out, "a", compression=zipfile.ZIP_DEFLATED) as z:
            files = self.latr.files()
            for name, blob in files.items():
                z.writestr(_MEMBER + name, blob)
            z.writestr(_MEMBER + _META, serialization.to_json(_manifest(self, files)))
        _write_or_stream(path, out.getvalue())

    @classmethod
    def load(
        cls,
        path: str | Path | io.BufferedIOBase,
        env: Any = None,
        device: torch.device | str = "auto",
        custom_objects: dict[str, Any] | None = None,
        print_system_info: bool = False,
        force_reset: bool = True,
        teacher: Teacher | None = None,
        **kwargs: Any,
    ) -> Any:
        """Load what :meth:`save` wrote, without unpickling anything.

        See :mod:`latr.learners.serialization`; ``teacher`` is re-attached (teachers are not
        saved).

        Raises:
            LATRError: the archive holds no LATR state (saved by the plain algorithm), is
                corrupt, or its parts do not belong together.
        """
        where, data = _read_source(path)
        hint = "save the model again with model.save()"
        members = serialization.read_zip(data, where, hint)
        if _MEMBER + _META not in members:
            base = getattr(cls, "latr_base", cls).__name__
            raise LATRError(
                f"{where} holds no LATR state (saved by plain {base}, or by an older latr); "
                f"load it with {base}.load, or with latr.learners.sb3.load_agent for a directory"
            )
        meta = _check_manifest(members[_MEMBER + _META], f"{where} (member {_MEMBER}{_META})", hint)
        if meta["algorithm"] != getattr(cls, "latr_base", cls).__name__ or not meta["latr"]:
            raise LATRError(f"{where} holds a {meta['algorithm']} agent, not {cls.__name__}")
        files = {name: members.get(_MEMBER + name) for name in meta["files"]}
        _check_files(meta, files, lambda n: f"{where} (member {_MEMBER}{n})", hint)
        model = serialization.load_sb3_zip(
            data,
            cls,
            where,
            env=env,
            hint=hint,
            custom_objects=custom_objects,
            device=device,
            print_system_info=print_system_info,
            force_reset=force_reset,
            **kwargs,
        )
        _restore_latr(model, meta, files, lambda n: f"{where} (member {_MEMBER}{n})", hint, teacher)
        return model

    def save_replay_buffer(self, path: str | Path | io.BufferedIOBase) -> None:
        """The replay buffer as a data-only ``.npz`` (SB3's own writes a pickle)."""
        assert self.replay_buffer is not None
        _write_or_stream(path, serialization.replay_buffer_bytes(self.replay_buffer))

    def load_replay_buffer(
        self, path: str | Path | io.BufferedIOBase, truncate_last_traj: bool = True
    ) -> None:
        """Read what :meth:`save_replay_buffer` wrote; a pickle is refused, never unpickled."""
        where, data = _read_source(path)
        assert self.replay_buffer is not None
        serialization.restore_replay_buffer(
            self.replay_buffer, data, where, "save it again with save_replay_buffer()"
        )


_LATR_CLASSES: dict[type, type] = {}


def latr_class(base: type[OffPolicyAlgorithm]) -> type[Any]:
    """The LATR version of an SB3 off-policy algorithm class (cached, picklable by name)."""
    if not (isinstance(base, type) and issubclass(base, OffPolicyAlgorithm)):
        raise LATRError(f"{base!r} is not a Stable-Baselines3 off-policy algorithm class")
    if issubclass(base, LATRMixin):
        return base
    if base not in _LATR_CLASSES:
        cls = type(
            f"LATR{base.__name__}", (LATRMixin, base), {"__module__": __name__, "latr_base": base}
        )
        globals()[cls.__name__] = cls  # so that pickle and SB3's loader find it
        _LATR_CLASSES[base] = cls
    return _LATR_CLASSES[base]


class LATRDQN(LATRMixin, DQN):
    """DQN with LATR: the paper's learner (IV-A, IV-B, IV-C)."""

    latr_base = DQN


_LATR_CLASSES[DQN] = LATRDQN


def _algorithms() -> dict[str, type[OffPolicyAlgorithm]]:
    algos: dict[str, type[OffPolicyAlgorithm]] = {"dqn": DQN, "ddpg": DDPG, "td3": TD3, "sac": SAC}
    try:
        from sb3_contrib import QRDQN

        algos["qrdqn"] = QRDQN
    except ImportError:  # pragma: no cover - sb3-contrib is a dependency
        pass
    return algos


ALGORITHMS = _algorithms()


def algorithm_class(name: str) -> type[OffPolicyAlgorithm]:
    """SB3 class for an algorithm name; the error lists the valid names."""
    key = name.lower()
    if key not in ALGORITHMS:
        raise LATRError(f"unknown algorithm {name!r}; valid: {', '.join(sorted(ALGORITHMS))}")
    return ALGORITHMS[key]


class _EpisodesDone(Exception):
    """Raised by :class:`StopAfterEpisodes` before a rollout that would start a new episode."""


def load_model_file(path: str | Path, env: Any | None = None, **kwargs: Any) -> BaseAlgorithm:
    """Load any SB3 archive of an algorithm in :data:`ALGORITHMS` (say, a teacher's policy).

    The algorithm is the one whose policy module the archive names; nothing in the archive is
    unpickled (:func:`latr.learners.serialization.load_sb3_zip`).

    Raises:
        LATRError: the file is missing, corrupt, or not a model of a known algorithm.
    """
    path = Path(path)
    hint = "give a model saved by Stable-Baselines3's save() or by latr"
    data = serialization.read_file(path, hint)
    members = serialization.read_zip(data, str(path), hint)
    if "data" not in members:
        raise LATRError(f"{path} has no 'data' member: not a Stable-Baselines3 model; {hint}")
    saved = serialization.read_json(members["data"], f"{path} (member 'data')", hint)
    module = saved.get("policy_class", {})
    module = module.get("__module__") if isinstance(module, dict) else None
    for cls in ALGORITHMS.values():
        if module in {p.__module__ for p in cls.policy_aliases.values()}:
            return serialization.load_sb3_zip(data, cls, str(path), env=env, hint=hint, **kwargs)
    raise LATRError(
        f"{path}: its policy (module {module!r}) belongs to none of {', '.join(sorted(ALGORITHMS))}"
        f"; {hint}"
    )


class StopAfterEpisodes(BaseCallback):
    """Stop SB3's ``learn`` once ``n_episodes`` episodes have finished (and been trained on).

    SB3's loop collects a rollout of ``train_freq`` frames, then trains on it. The stop comes at
    the start of the next rollout, before its first action, so the environment runs no frame
    past the last episode (``train_freq`` of one frame, as in the paper, or counted in
    episodes). With a ``train_freq`` of n > 1 frames a rollout can outlast the last episode:
    then the stop comes at the next frame's ``on_step``, before SB3 stores that frame, which
    the environment has run but the learner never sees or trains on.
    ``on_episode`` is called with the number of finished episodes.
    """

    def __init__(self, n_episodes: int, on_episode: Callable[[int], None] | None = None) -> None:
        super().__init__()
        self.n_episodes = n_episodes
        self.finished = 0
        self.on_episode = on_episode

    def _on_rollout_start(self) -> None:
        if self.finished >= self.n_episodes:
            raise _EpisodesDone

    def _on_step(self) -> bool:
        if self.finished >= self.n_episodes:
            return False
        done = int(np.sum(self.locals["dones"]))
        if done:
            self.finished += done
            if self.on_episode is not None:
                self.on_episode(self.finished)
        return True


def learn_episodes(
    model: OffPolicyAlgorithm,
    n_episodes: int,
    callback: BaseCallback | None = None,
    on_episode: Callable[[int], None] | None = None,
    total_timesteps: int | None = None,
    reset_num_timesteps: bool = False,
    progress_bar: bool = False,
    **learn_kwargs: Any,
) -> OffPolicyAlgorithm:
    """Run ``n_episodes`` more episodes of SB3's ``learn`` (Algorithm 1, ``for e = 1..M``).

    Works for LATR and plain algorithms alike; for LATR no teaching is requested for an episode
    past the last one. A second call continues the run: the step counter, the warm-up
    (``learning_starts``), the schedules and LATR's episode count go on where they stopped
    (``reset_num_timesteps=False``, the default here, unlike SB3's ``learn``).

    Args:
        model: an SB3 off-policy model (LATR or plain).
        n_episodes: episodes to run (>= 1).
        callback: an SB3 callback called as by ``learn``.
        on_episode: called with the number of episodes finished in this call.
        total_timesteps: frames over which SB3's schedules (a decaying epsilon, a learning-rate
            schedule) run from start to end, counted from this call's start. Default: the
            episodes times the environment's time limit (``spec.max_episode_steps``, or the
            env's own ``max_episode_steps`` attribute) where it has one, an upper bound of the
            frames to come; without a time limit, schedules do not move (a warning says so
            when one would). Learning stops early, with a
            warning, if these frames run out before the episodes do.
        reset_num_timesteps: restart SB3's step counter, warm-up and schedules from zero.
        progress_bar: SB3's progress bar over ``total_timesteps``.
        **learn_kwargs: passed to SB3's ``learn`` (``log_interval``, ``tb_log_name``).
    """
    if n_episodes < 1:
        raise LATRError(f"n_episodes must be >= 1, got {n_episodes}")
    if total_timesteps is None:
        total_timesteps = _default_horizon(model, n_episodes)
    elif total_timesteps < 1:
        raise LATRError(f"total_timesteps must be >= 1, got {total_timesteps}")
    if isinstance(model, LATRMixin):
        model.latr.last_episode = model.latr.episode - 1 + n_episodes
    stop = StopAfterEpisodes(n_episodes, on_episode)
    callbacks: list[BaseCallback] = [stop] if callback is None else [stop, callback]
    if progress_bar:
        callbacks.append(ProgressBarCallback())
    every = CallbackList(callbacks)
    try:
        model.learn(
            total_timesteps=total_timesteps,
            callback=every,
            reset_num_timesteps=reset_num_timesteps,
            **learn_kwargs,
        )
    except _EpisodesDone:
        every.on_training_end()  # what SB3's learn does when its loop ends
    if stop.finished < n_episodes:
        warnings.warn(
            f"learn_episodes: total_timesteps={total_timesteps} ran out after {stop.finished} "
            f"of {n_episodes} episodes",
            stacklevel=2,
        )
    return model


def _default_horizon(model: OffPolicyAlgorithm, n_episodes: int) -> int:
    """``n_episodes`` x the env's time limit, or 2**62 (schedules frozen) without one."""
    env, limit = model.get_env(), None
    if env is not None:
        limit = getattr(env.get_attr("spec")[0], "max_episode_steps", None)
        if limit is None:  # an env that truncates itself may say where (``max_episode_steps``)
            try:
                limit = env.get_attr("max_episode_steps")[0]
            except AttributeError:
                limit = None
    if limit:
        return int(n_episodes * limit)
    moving = getattr(model, "exploration_initial_eps", 0.0) != getattr(
        model, "exploration_final_eps", 0.0
    ) or callable(model.learning_rate)
    if moving:
        warnings.warn(
            "learn_episodes: the environment has no time limit, so SB3's schedules do not move; "
            "pass total_timesteps= to set their horizon",
            stacklevel=3,
        )
    return 2**62


# ---- saving and loading ------------------------------------------------------------------
_META = "latr.json"
_MEMBER = "latr/"  # prefix of LATR's members in an archive written by LATRMixin.save
_FORMAT = 2
_REPLAY = "replay_buffer.npz"
_DIR_HINT = (
    "save the agent again with save_agent() (or `latr train`), and copy an agent directory "
    "only as a whole"
)


def _manifest(model: BaseAlgorithm, files: dict[str, bytes]) -> dict[str, Any]:
    """``latr.json``: what the agent is, and the SHA-256 of every file that belongs to it."""
    meta: dict[str, Any] = {
        "format": _FORMAT,
        "algorithm": getattr(model, "latr_base", type(model)).__name__,
        "latr": isinstance(model, LATRMixin),
        "files": {name: serialization.sha256(blob) for name, blob in sorted(files.items())},
    }
    if isinstance(model, LATRMixin):
        meta["config"] = model.latr.config.to_dict()
        meta["seed"] = model.latr.seed
    meta["checksum"] = serialization.sha256(serialization.to_json(meta))
    return meta


def _check_manifest(raw: bytes, where: str, hint: str) -> dict[str, Any]:
    """Parse and check ``latr.json``: its own checksum, format, algorithm and file list."""
    meta = serialization.read_json(raw, where, hint)
    claimed = meta.pop("checksum", None)
    if meta.get("format") != _FORMAT:
        raise LATRError(
            f"{where} has format {meta.get('format')!r}; this latr reads format {_FORMAT} "
            f"(format 1 kept LATR's state in a pickle, which is no longer read); {hint}"
        )
    if claimed != serialization.sha256(serialization.to_json(meta)):
        raise LATRError(f"{where} is damaged or was edited (its checksum does not match); {hint}")
    by_name = {cls.__name__: cls for cls in ALGORITHMS.values()}
    files = meta.get("files")
    if (
        meta.get("algorithm") not in by_name
        or not isinstance(meta.get("latr"), bool)
        or not isinstance(files, dict)
        or not all(isinstance(k, str) and isinstance(v, str) for k, v in files.items())
    ):
        raise LATRError(
            f"{where}: needs 'algorithm' (one of {sorted(by_name)}), 'latr' (true/false) and "
            f"'files' (name -> sha256); {hint}"
        )
    if meta["latr"] and not set(STATE_FILES) <= set(files):
        raise LATRError(f"{where}: a LATR agent lists {list(STATE_FILES)}; {hint}")
    if meta["latr"] and not isinstance(meta.get("config"), dict):
        raise LATRError(f"{where}: a LATR agent needs its 'config'; {hint}")
    return meta


def _check_files(
    meta: dict[str, Any],
    files: dict[str, bytes | None],
    where: Callable[[str], str],
    hint: str,
) -> None:
    """Every file ``latr.json`` lists is present and has the SHA-256 it records."""
    for name, digest in meta["files"].items():
        blob = files.get(name)
        if blob is None:
            raise LATRError(f"{where(name)} is missing; {hint}")
        if serialization.sha256(blob) != digest:
            raise LATRError(
                f"{where(name)} does not match latr.json (truncated, damaged, modified or "
                f"taken from another run); {hint}"
            )


def _restore_latr(
    model: Any,
    meta: dict[str, Any],
    files: dict[str, bytes | None],
    where: Callable[[str], str],
    hint: str,
    teacher: Teacher | None,
) -> None:
    """Rebuild ``model.latr`` from checked files (config from ``latr.json``)."""
    try:
        config = LATRConfig.from_dict(meta["config"])
    except (KeyError, TypeError, ValueError) as err:
        raise LATRError(f"{where(_META)}: its config is invalid ({err}); {hint}") from err
    seed = meta.get("seed")
    if not isinstance(seed, int):
        raise LATRError(f"{where(_META)}: needs the integer 'seed' of LATR's generator; {hint}")
    state = LATRState(config, model.observation_space, model.action_space, teacher, seed=seed)
    state.restore({k: v for k, v in files.items() if v is not None}, where, hint)
    model.latr = state


def _read_source(path: str | Path | io.BufferedIOBase) -> tuple[str, bytes]:
    """(name, bytes) of a path (SB3's ``.zip`` suffix added where the name has none) or stream."""
    if isinstance(path, io.BufferedIOBase):
        return "<stream>", path.read()
    p = Path(path)
    if not p.exists() and not p.suffix:
        p = p.with_suffix(".zip")
    return str(p), serialization.read_file(p, "check the path")


def _write_or_stream(path: str | Path | io.BufferedIOBase, data: bytes) -> None:
    """Write to a stream, or atomically to a path (``.zip`` added where it has no suffix)."""
    if isinstance(path, io.BufferedIOBase):
        path.write(data)
        return
    p = Path(path)
    if not p.suffix:
        p = p.with_suffix(".zip")
    p.parent.mkdir(parents=True, exist_ok=True)
    write_bytes_atomic(p, data)


def save_agent(model: BaseAlgorithm, path: str | Path, include_replay_buffer: bool = False) -> Path:
    """Save an agent (and, for LATR, its demonstration buffer and state) into directory ``path``.

    Layout, every file data-only: ``model.zip`` (SB3's archive; its pickled entries are never
    read back, see :mod:`latr.learners.serialization`), ``latr.json`` (algorithm, LATR config
    and the SHA-256 of every other file, so that files of different runs or damaged files are
    refused), for LATR ``latr_state.json``, ``estimator.pt`` (weights-only tensors) and
    ``demo_buffer.npz``, and with ``include_replay_buffer`` ``replay_buffer.npz``, so that
    training continues after :func:`load_agent` without a new warm-up.

    Written into a temporary directory first (every file flushed to disk) and moved into place,
    so an interrupted save never leaves a half-written agent; an older agent at ``path`` is
    replaced as a whole.
    """
    path = Path(path)
    files = {"model.zip": serialization.sb3_zip_bytes(model)}
    if isinstance(model, LATRMixin):
        files.update(model.latr.files())
    if include_replay_buffer:
        rb = getattr(model, "replay_buffer", None)
        if rb is None:
            raise LATRError(f"{type(model).__name__} has no replay buffer to save")
        files[_REPLAY] = serialization.replay_buffer_bytes(rb)
    files[_META] = serialization.to_json(_manifest(model, files))
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(dir=path.parent, prefix=f".{path.name}."))
    try:
        for name, blob in files.items():
            write_bytes_atomic(tmp / name, blob)
        if path.exists():
            old = path.with_name(f".{path.name}.old")
            shutil.rmtree(old, ignore_errors=True)
            path.rename(old)
            tmp.rename(path)
            shutil.rmtree(old)
        else:
            tmp.rename(path)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return path


def load_agent(
    path: str | Path,
    env: gym.Env | Any | None = None,
    teacher: Teacher | None = None,
    **kwargs: Any,
) -> BaseAlgorithm:
    """Load what :func:`save_agent` wrote, checking it first; nothing in it is unpickled.

    Args:
        path: the agent directory.
        env: the environment to continue training in (its spaces must match the saved ones).
        teacher: re-attached to a LATR agent (teachers are not saved).
        **kwargs: passed to SB3's ``load`` (``device``, attributes to override).

    Raises:
        LATRError: naming the file and what to do, for a missing, truncated, damaged or edited
            file, files of different runs, a config that differs between ``latr.json`` and the
            state, LATR state in a directory that says ``latr: false``, or a demonstration or
            replay buffer whose shapes do not fit the model.
    """
    path = Path(path)
    meta_file = path / _META
    if not path.is_dir() or not meta_file.is_file():
        raise LATRError(f"{path} is not a saved agent (no {_META}); save one with save_agent()")
    meta = _check_manifest(serialization.read_file(meta_file, _DIR_HINT), str(meta_file), _DIR_HINT)
    listed = set(meta["files"])
    stray = sorted(
        name
        for name in (*STATE_FILES, _REPLAY, "latr_state.pt")
        if (path / name).exists() and name not in listed
    )
    if stray:
        kind = "LATR state" if set(stray) & {*STATE_FILES, "latr_state.pt"} else "files"
        raise LATRError(
            f"{path} holds {kind} ({', '.join(stray)}) that {meta_file} does not list "
            f"(it says latr: {str(meta['latr']).lower()}); {_DIR_HINT}"
        )
    files: dict[str, bytes | None] = {
        name: serialization.read_file(path / name, _DIR_HINT) for name in sorted(listed)
    }
    _check_files(meta, files, lambda n: str(path / n), _DIR_HINT)
    base = {cls.__name__: cls for cls in ALGORITHMS.values()}[meta["algorithm"]]
    cls = latr_class(base) if meta["latr"] else base
    data = files["model.zip"]
    assert data is not None
    model = serialization.load_sb3_zip(
        data, cls, str(path / "model.zip"), env=env, hint=_DIR_HINT, **kwargs
    )
    if meta["latr"]:
        _restore_latr(model, meta, files, lambda n: str(path / n), _DIR_HINT, teacher)
    replay = files.get(_REPLAY)
    if replay is not None:
        assert isinstance(model, OffPolicyAlgorithm) and model.replay_buffer is not None
        serialization.restore_replay_buffer(
            model.replay_buffer, replay, str(path / _REPLAY), _DIR_HINT
        )
    return model
