"""LATR over Stable-Baselines3 off-policy algorithms: a thin adapter over :mod:`latr.core.loop`.

:func:`latr_class` turns any SB3 :class:`~stable_baselines3.common.off_policy_algorithm.
OffPolicyAlgorithm` that learns from a replay buffer (DQN, QR-DQN, DDPG, TD3, SAC) into its LATR
version; :data:`LATRDQN` is the one the paper uses. SB3's own loop (``learn``) still runs the
episodes; the mixin calls Algorithm 1's steps (:class:`latr.core.loop.LATRLoop`) from three of
its hooks:

- at the start of episode e (Algorithm 1, lines 4-8): :meth:`~latr.core.loop.LATRLoop.
  start_episode`, before the episode's first action;
- every frame (lines 14-15): after the algorithm's own ``train(gradient_steps)`` from the replay
  buffer, ``N_demo * gradient_steps`` more updates with the *same* ``train`` sampled from the
  demonstration buffer. With DQN's ``train_freq=1, gradient_steps=1`` that is the paper's
  1 + N_demo updates per frame; other settings keep the ratio of N_demo demonstration updates per
  replay update;
- at the end of every episode (line 17, Algorithm 4), after that frame's updates:
  :meth:`~latr.core.loop.LATRLoop.end_episode`, with the replay buffer's transitions in
  insertion order.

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
import shutil
import tempfile
import warnings
import zipfile
from collections.abc import Callable
from dataclasses import asdict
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
from latr.core.estimator import EstimatorError
from latr.core.loop import (
    DEMO_LABELS,
    EpisodeRecord,
    LATRConfig,
    LATRLoop,
    ReplayTransitions,
    TeachingEvent,
)
from latr.core.teacher import Teacher, TeachingError, check_teacher
from latr.learners import serialization
from latr.learners.errors import LATRError

__all__ = [  # re-exported from latr.core.loop, where they live
    "DEMO_LABELS",
    "EpisodeRecord",
    "LATRConfig",
    "LATRError",
    "TeachingEvent",
]


STATE_FILES = ("latr_state.json", "estimator.pt", "demo_buffer.npz")
"""The files (or archive members) of LATR's state beside the SB3 model."""


class LATRState(LATRLoop):
    """LATR's state beside an SB3 algorithm (:class:`latr.core.loop.LATRLoop`), data-only files.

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
        # SB3 stores Box actions scaled to [-1, 1]: estimates are kept inside those bounds.
        bounds = None
        if isinstance(action_space, gym.spaces.Box):
            ones = np.ones(action_space.shape, dtype=np.float32)
            bounds = (-ones, ones)
        super().__init__(config, observation_space, action_space, teacher, seed, bounds=bounds)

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
    """Lets the algorithm's ``train`` sample the demonstration buffer like its replay buffer.

    With ``n_steps`` > 1 (a learner with n-step replay, SB3's ``NStepReplayBuffer``) the rows
    get n-step returns over their demonstration's frames and their discounts, as the replay's
    do.
    """

    def __init__(
        self, state: LATRState, device: torch.device, n_steps: int = 1, gamma: float = 1.0
    ) -> None:
        self.state = state
        self.device = device
        self.n_steps = n_steps
        self.gamma = gamma

    def sample(self, batch_size: int, env: VecNormalize | None = None) -> ReplayBufferSamples:
        discounts = None
        if self.n_steps > 1:
            b, discounts = self.state.sample_demo_n_step(batch_size, self.n_steps, self.gamma)
        else:
            b = self.state.sample_demo(batch_size)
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
            discounts=None if discounts is None else t(discounts.reshape(-1, 1)),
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
        """Algorithm 1, line 15: N_demo updates per replay update, sampled from D_demo."""
        latr = self.latr
        n = latr.demo_updates_due(gradient_steps)
        if not n:
            return
        values = self.logger.name_to_value
        own = {k: values[k] for k in ("train/loss", "train/n_updates") if k in values}
        replay = self.replay_buffer
        self.replay_buffer = _DemoSampler(  # type: ignore[assignment]
            latr, self.device, self.n_steps, self.gamma
        )
        try:
            super().train(gradient_steps=n, batch_size=batch_size)
        finally:
            self.replay_buffer = replay
        latr.count_demo_updates(n)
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
        self.latr.observe(float(reward[0]), bool(dones[0]), infos[0])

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
            latr.start_episode(self)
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
        """Line 17 (and lines 4-8 of the next episode) once an ended episode's updates ran."""
        self.latr.flush(self, self.num_timesteps)

    # ---- what LATR needs from the algorithm (latr.core.loop.Learner) ---------------------
    def replay_transitions(self) -> ReplayTransitions:
        """The replay buffer's transitions in insertion order (Algorithm 4, line 2).

        Rows in insertion order, so that the estimator's held-out rows stay the same as the
        buffer grows; views while the ring has not wrapped, a reordered copy after.
        """
        rb = self.replay_buffer
        assert rb is not None
        rows: slice | np.ndarray = slice(0, rb.pos)
        if rb.full:
            rows = (rb.pos + np.arange(rb.buffer_size)) % rb.buffer_size
        return ReplayTransitions(
            rb.observations[rows, 0], rb.next_observations[rows, 0], rb.actions[rows, 0]
        )

    def buffer_actions(self, actions: np.ndarray) -> np.ndarray:
        """Box actions: a teacher's hidden actions as SB3 stores actions.

        Clipped into the action space (what an env that bounds its actions executes), then
        scaled to [-1, 1], so that ``demo_mse`` compares like with like; Discrete actions are
        returned as they are.
        """
        space = self.action_space
        if not isinstance(space, gym.spaces.Box):
            return actions
        actions = np.asarray(actions, np.float32).reshape(-1, *space.shape)
        actions = np.clip(actions, space.low, space.high)
        return self.policy.scale_action(actions)

    def log_value(self, key: str, value: float) -> None:
        """Record a value in SB3's logger (TensorBoard included)."""
        self.logger.record(key, value)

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
    from latr.learners.double_dqn import DoubleDQN

    algos: dict[str, type[OffPolicyAlgorithm]] = {
        "dqn": DQN,
        "double_dqn": DoubleDQN,
        "ddpg": DDPG,
        "td3": TD3,
        "sac": SAC,
    }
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
