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

import json
import math
import shutil
import tempfile
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import torch
from stable_baselines3 import DDPG, DQN, SAC, TD3
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.off_policy_algorithm import OffPolicyAlgorithm
from stable_baselines3.common.type_aliases import ReplayBufferSamples
from stable_baselines3.common.vec_env import VecNormalize

from latr.core.demo_buffer import DemonstrationBuffer
from latr.core.estimator import ActionEstimator, EstimatorConfig, FitResult
from latr.core.schedule import DemoSchedule
from latr.core.teacher import Teacher, TeachingError, check_teacher
from latr.core.trigger import Rule, TeachingTrigger


class LATRError(ValueError):
    """LATR used with an algorithm, space or setting it does not support."""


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
            minibatches), separate from the algorithm's.
        strict: checkTeaching requests when the ratio is < ir instead of the paper's <= ir (a
            tie then counts as improved); see :mod:`latr.core.trigger`.
    """

    window: int = 5
    improve_threshold: float = 1.0
    interval: int = 5
    rule: Rule = "paper"
    n_demo_ini: float = 10.0
    decay_ratio: float = 2.0
    demo_capacity: int = 200_000
    estimator: EstimatorConfig = field(default_factory=EstimatorConfig)
    seed: int = 0
    strict: bool = False

    def __post_init__(self) -> None:
        self.trigger()  # validates k, ir, m, rule
        self.schedule()  # validates N_demo_ini, r_d
        if self.demo_capacity < 1:
            raise LATRError(f"demo_capacity must be >= 1, got {self.demo_capacity}")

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
        n_demo: N_demo used during this episode.
        demo_transitions: transitions in the demonstration buffer during the episode.
        estimator_loss: training loss of the estimator at this episode's end.
        estimator_score: held-out accuracy (Discrete) or R^2 (Box) at this episode's end.
        demo_accuracy: agreement of the demonstration labels with hidden teacher actions, if known.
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


@dataclass(frozen=True)
class TeachingEvent:
    """One teaching request and its outcome (``"stored"`` or ``"failed"``)."""

    episode: int
    outcome: str
    transitions: int
    demo_return: float
    source: str


class LATRState:
    """Everything LATR keeps beside the algorithm: counters, demonstration buffer, estimator."""

    def __init__(
        self,
        config: LATRConfig,
        observation_space: gym.Space,
        action_space: gym.Space,
        teacher: Teacher | None,
    ) -> None:
        if not isinstance(observation_space, gym.spaces.Box):
            raise LATRError(f"LATR needs a Box observation space, got {observation_space}")
        if teacher is not None:
            check_teacher(teacher, observation_space, action_space)
        self.config = config
        self.trigger = config.trigger()
        self.schedule = config.schedule()
        self.teacher = teacher
        self.rng = np.random.default_rng(config.seed)
        self.estimator = ActionEstimator(observation_space, action_space, config.estimator)
        dtype = np.int64 if isinstance(action_space, gym.spaces.Discrete) else np.float32
        self.demo_buffer = DemonstrationBuffer(
            config.demo_capacity, observation_space.shape, self.estimator.action_shape, dtype
        )
        self.episode = 1  # e of the episode being played
        self.e_prev: int | None = None
        self.n_demo = 0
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

    @property
    def n_requests(self) -> int:
        """Teaching requests so far."""
        return len(self.events)

    @property
    def n_taught(self) -> int:
        """Teachings stored so far (requests minus failed teachings)."""
        return sum(ev.outcome == "stored" for ev in self.events)

    # ---- persistence ---------------------------------------------------------------------
    def state(self) -> dict[str, Any]:
        """Counters, logs and estimator (the buffer is saved on its own)."""
        return {
            "config": self.config.to_dict(),
            "episode": self.episode,
            "e_prev": self.e_prev,
            "n_demo": self.n_demo,
            "requested": self.requested,
            "taught": self.taught,
            "current_return": self.current_return,
            "current_length": self.current_length,
            "episode_rewards": self.episode_rewards,
            "history": [asdict(h) for h in self.history],
            "events": [asdict(ev) for ev in self.events],
            "rng": self.rng.bit_generator.state,
            "estimator": self.estimator.state_dict(),
        }

    def load_state(self, s: dict[str, Any]) -> None:
        """Restore what :meth:`state` returned."""
        for name in ("episode", "e_prev", "n_demo", "requested", "taught"):
            setattr(self, name, s[name])
        self.current_return = s["current_return"]
        self.current_length = s["current_length"]
        self.episode_rewards = list(s["episode_rewards"])
        self.history = [EpisodeRecord(**h) for h in s["history"]]
        self.events = [TeachingEvent(**ev) for ev in s["events"]]
        self.rng.bit_generator.state = s["rng"]
        self.estimator.load_state_dict(s["estimator"])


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
            self._latr_config, self.observation_space, self.action_space, self._latr_teacher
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

    def learn(self, *args: Any, **kwargs: Any) -> Any:
        """SB3's ``learn``; an episode that ended on the last step is closed before returning."""
        try:
            return super().learn(*args, **kwargs)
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
        latr.demo_buffer.relabel(latr.estimator)
        success = info.get("is_success")
        record = EpisodeRecord(
            episode=latr.episode,
            reward=latr.current_return,
            length=latr.current_length,
            success=None if success is None else bool(success),
            timesteps=self.num_timesteps,
            requested=latr.requested,
            taught=latr.taught,
            n_demo=latr.n_demo,
            demo_transitions=len(latr.demo_buffer),
            estimator_loss=latr.last_fit.loss,
            estimator_score=latr.last_fit.score,
            demo_accuracy=latr.demo_buffer.label_accuracy(),
        )
        latr.history.append(record)
        latr.current_return, latr.current_length = 0.0, 0
        latr.episode += 1
        if latr.last_episode is None or latr.episode <= latr.last_episode:
            self._start_episode()
        self._log_episode(record)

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
        latr.requested = latr.taught = False
        if latr.teacher is not None and latr.trigger.should_request(latr.episode_rewards, e):
            latr.requested = True
            demo = latr.teacher.demonstrate(latr.rng)
            if demo is None:  # "teaching failed": nothing is stored (paper IV-B-2)
                latr.events.append(TeachingEvent(e, "failed", 0, math.nan, ""))
            else:
                demo.check_space(self.observation_space)
                latr.demo_buffer.add(demo)
                latr.demo_buffer.relabel(latr.estimator)
                latr.e_prev = e
                latr.taught = True
                latr.events.append(
                    TeachingEvent(e, "stored", len(demo), demo.episode_return, demo.source)
                )
        # Algorithm 3, line 2: N_demo for the frames of episode e
        latr.n_demo = latr.schedule.n_demo(e, latr.e_prev)

    def _log_episode(self, rec: EpisodeRecord) -> None:
        latr = self.latr
        log = self.logger.record
        log("rollout/episode_reward", rec.reward)
        log("teaching/requests", latr.n_requests)
        log("teaching/taught", latr.n_taught)
        log("teaching/failed", latr.n_requests - latr.n_taught)
        log("teaching/n_demo", latr.n_demo)
        log("teaching/demo_transitions", len(latr.demo_buffer))
        key = "estimator/accuracy" if latr.estimator.discrete else "estimator/r2"
        log(key, rec.estimator_score)
        log("estimator/loss", rec.estimator_loss)
        if rec.demo_accuracy is not None:
            log("estimator/demo_accuracy", rec.demo_accuracy)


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


class StopAfterEpisodes(BaseCallback):
    """Stop SB3's ``learn`` once ``n_episodes`` episodes have finished (and been stored).

    SB3 calls ``on_step`` before storing the step's transition, so the stop happens on the step
    after the last episode ended: that step is never stored or trained on, for LATR and the plain
    algorithm alike. ``on_episode`` is called with the number of finished episodes.
    """

    def __init__(self, n_episodes: int, on_episode: Callable[[int], None] | None = None) -> None:
        super().__init__()
        self.n_episodes = n_episodes
        self.finished = 0
        self.on_episode = on_episode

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
    **learn_kwargs: Any,
) -> OffPolicyAlgorithm:
    """Run ``n_episodes`` more episodes of SB3's ``learn`` (Algorithm 1, ``for e = 1..M``).

    Works for LATR and plain algorithms alike; for LATR no teaching is requested for an episode
    past the last one.
    """
    if n_episodes < 1:
        raise LATRError(f"n_episodes must be >= 1, got {n_episodes}")
    if isinstance(model, LATRMixin):
        model.latr.last_episode = model.latr.episode - 1 + n_episodes
    stop = StopAfterEpisodes(n_episodes, on_episode)
    callbacks: list[BaseCallback] = [stop] if callback is None else [stop, callback]
    model.learn(total_timesteps=2**62, callback=callbacks, **learn_kwargs)
    return model


# ---- saving and loading ------------------------------------------------------------------
_META = "latr.json"


def save_agent(model: BaseAlgorithm, path: str | Path) -> Path:
    """Save an agent (and, for LATR, its demonstration buffer and state) into directory ``path``.

    Written into a temporary directory first and moved into place, so an interrupted save never
    leaves a half-written agent. Layout: ``model.zip`` (SB3), ``latr.json`` (algorithm and
    config), and for LATR ``latr_state.pt`` and ``demo_buffer.npz``.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(dir=path.parent, prefix=f".{path.name}."))
    try:
        model.save(tmp / "model.zip")
        base = getattr(model, "latr_base", type(model))
        meta: dict[str, Any] = {"algorithm": base.__name__, "latr": isinstance(model, LATRMixin)}
        if isinstance(model, LATRMixin):
            meta["config"] = model.latr.config.to_dict()
            torch.save(model.latr.state(), tmp / "latr_state.pt")
            model.latr.demo_buffer.save(tmp / "demo_buffer.npz")
        (tmp / _META).write_text(json.dumps(meta, indent=2))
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
    """Load what :func:`save_agent` wrote; ``teacher`` is re-attached (teachers are not saved)."""
    path = Path(path)
    meta_file = path / _META
    if not meta_file.is_file():
        raise LATRError(f"{path} is not a saved agent (no {_META}); save one with save_agent()")
    meta = json.loads(meta_file.read_text())
    by_name = {cls.__name__: cls for cls in ALGORITHMS.values()}
    if meta["algorithm"] not in by_name:
        raise LATRError(f"saved algorithm {meta['algorithm']!r} unknown; valid: {sorted(by_name)}")
    base = by_name[meta["algorithm"]]
    if not meta["latr"]:
        return base.load(path / "model.zip", env=env, **kwargs)
    model = latr_class(base).load(path / "model.zip", env=env, **kwargs)
    assert isinstance(model, LATRMixin)
    config = LATRConfig.from_dict(meta["config"])
    state = torch.load(path / "latr_state.pt", weights_only=False)
    model.latr = LATRState(config, model.observation_space, model.action_space, teacher)
    model.latr.load_state(state)
    try:
        model.latr.demo_buffer = DemonstrationBuffer.load(path / "demo_buffer.npz")
    except TeachingError as err:
        raise LATRError(f"{path}: {err}") from err
    return model
