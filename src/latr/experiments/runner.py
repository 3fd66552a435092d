"""One training run, plain or LATR, with its per-episode log.

Used by ``latr train`` and by the reproductions.

A run directory holds ``episodes.csv`` (one row per episode), ``summary.json`` (written last:
its presence marks a finished run), ``agent/`` (the trained agent, LATR's demonstration buffer
included) and ``tb/`` (TensorBoard logs). Everything is written to temporary names and moved
into place, so an interrupted run leaves no half-written result behind. A directory that already
holds a run is refused (:func:`latr.experiments.files.check_run_dir`): a second run would mix
its TensorBoard logs with the first's.
"""

from __future__ import annotations

import csv
import json
import math
import time
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import torch
from gymnasium import spaces
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.off_policy_algorithm import OffPolicyAlgorithm

import latr.envs  # noqa: F401  (registers the project's environments)
from latr.core.teacher import Teacher
from latr.experiments.files import check_run_dir, write_text_atomic
from latr.experiments.tables import csv_text
from latr.learners.sb3 import (
    ALGORITHMS,
    LATRConfig,
    LATRError,
    LATRMixin,
    algorithm_class,
    latr_class,
    learn_episodes,
    save_agent,
)

EPISODE_COLUMNS = (
    "episode",
    "reward",
    "length",
    "success",
    "timesteps",
    "requested",
    "taught",
    "n_demo",
    "demo_transitions",
    "estimator_score",
    "demo_accuracy",
    "wall_time",
)
"""Columns every ``episodes.csv`` has; teaching columns are empty for a plain algorithm."""

LATER_COLUMNS = ("demo_updates", "demo_mse", "demo_clipped", "demo_return")
"""Columns written since (absent from older logs, so not required when reading):
demonstration updates made in the episode, and for Box actions the labels' squared error and
the fraction of labels clipped into the action bounds, and the return of the teaching stored
before the episode (see ``EpisodeRecord``)."""


ACTIVATIONS: dict[str, type[torch.nn.Module]] = {"tanh": torch.nn.Tanh, "relu": torch.nn.ReLU}
"""Hidden activations of :class:`DQNSettings` by name."""

ACTION_SPACES: dict[str, type[spaces.Space[Any]]] = {
    "dqn": spaces.Discrete,
    "double_dqn": spaces.Discrete,
    "qrdqn": spaces.Discrete,
    "ddpg": spaces.Box,
    "sac": spaces.Box,
    "td3": spaces.Box,
}
"""The kind of action space each algorithm acts in."""


@dataclass(frozen=True)
class DQNSettings:
    """The learner's DQN (paper IV-A-1) and the settings the paper leaves open.

    Attributes:
        net_arch: Q-network hidden layers (paper: 150-150).
        activation: hidden activation (paper: tanh).
        gamma: discount factor (paper: 0.95).
        epsilon: constant epsilon of epsilon-greedy exploration (paper: 0.2).
        learning_rate: Adam's learning rate (paper: 1e-3).
        batch_size: minibatch size (not in the paper).
        buffer_size: replay capacity (not in the paper; larger than a 750-episode run, so
            nothing is forgotten).
        learning_starts: frames before the first update (not in the paper).
        target_update_interval: frames between target-network copies (not in the paper).
        train_freq: frames between updates; 1 = every frame, as Algorithm 1 line 14.
        gradient_steps: updates per training call.
        double: Double DQN's target (:class:`latr.learners.double_dqn.DoubleDQN`; not the
            paper's, which used DQN): the online network picks the next action, the target
            network values it.
        n_steps: the updates' target bootstraps after this many frames (SB3's n-step
            returns, ``NStepReplayBuffer``); 1: the paper's one-step target. LATR's updates
            from D_demo use the same n over each demonstration's frames
            (``DemonstrationBuffer.get_n_step``).
    """

    net_arch: tuple[int, ...] = (150, 150)
    activation: str = "tanh"
    gamma: float = 0.95
    epsilon: float = 0.2
    learning_rate: float = 1e-3
    batch_size: int = 32
    buffer_size: int = 200_000
    learning_starts: int = 500
    target_update_interval: int = 100
    train_freq: int = 1
    gradient_steps: int = 1
    double: bool = False
    n_steps: int = 1

    def __post_init__(self) -> None:
        if not isinstance(self.double, bool):
            raise LATRError(f"double must be a bool, got {self.double!r}")
        if isinstance(self.n_steps, bool) or not isinstance(self.n_steps, int) or self.n_steps < 1:
            raise LATRError(f"n_steps must be an int >= 1, got {self.n_steps!r}")
        if self.activation not in ACTIVATIONS:
            raise LATRError(f"activation {self.activation!r} unknown; valid: {sorted(ACTIVATIONS)}")
        if not 0.0 < self.gamma <= 1.0:
            raise LATRError(f"gamma must lie in (0, 1], got {self.gamma}")
        if not 0.0 <= self.epsilon <= 1.0:
            raise LATRError(f"epsilon must lie in [0, 1], got {self.epsilon}")
        if not self.learning_rate > 0:
            raise LATRError(f"learning_rate must be > 0, got {self.learning_rate}")
        if not self.net_arch or min(self.net_arch) < 1:
            raise LATRError(f"net_arch must be layer sizes >= 1, got {self.net_arch}")
        for name in ("batch_size", "buffer_size", "target_update_interval", "train_freq"):
            if getattr(self, name) < 1:
                raise LATRError(f"{name} must be >= 1, got {getattr(self, name)}")
        if self.learning_starts < 0:
            raise LATRError(f"learning_starts must be >= 0, got {self.learning_starts}")
        if self.gradient_steps < 1 and self.gradient_steps != -1:
            raise LATRError(f"gradient_steps must be >= 1 or -1, got {self.gradient_steps}")

    def sb3_kwargs(self, seed: int) -> dict[str, Any]:
        """Keyword arguments of SB3's ``DQN`` for these settings."""
        return {
            "policy_kwargs": {
                "net_arch": list(self.net_arch),
                "activation_fn": ACTIVATIONS[self.activation],
            },
            "gamma": self.gamma,
            "learning_rate": self.learning_rate,
            # constant epsilon: SB3's linear schedule from eps to eps
            "exploration_initial_eps": self.epsilon,
            "exploration_final_eps": self.epsilon,
            "exploration_fraction": 1e-9,
            "batch_size": self.batch_size,
            "buffer_size": self.buffer_size,
            "learning_starts": self.learning_starts,
            "target_update_interval": self.target_update_interval,
            "train_freq": self.train_freq,
            "gradient_steps": self.gradient_steps,
            "n_steps": self.n_steps,
            "seed": seed,
            "verbose": 0,
        }


@dataclass(frozen=True)
class TrainSpec:
    """What one run trains.

    Attributes:
        env_id: a registered Gymnasium id.
        algorithm: an SB3 off-policy algorithm name (``dqn`` ...).
        latr: LATR's parameters, or None for the plain algorithm.
        seed: seed of the algorithm, the environment and LATR.
        episodes: M, episodes to run.
        dqn: the DQN settings (used when ``algorithm == "dqn"``).
        algo_kwargs: extra keyword arguments of the SB3 class (other algorithms).
        tensorboard: write TensorBoard logs.
        save_agent: save the trained agent into ``agent/``.
        env_kwargs: keyword arguments of ``gym.make`` (e.g. ``{"config": HacksawConfig(...)}``).
        info_keys: entries of the environment's ``info`` at each episode's last frame to log as
            extra columns of ``episodes.csv``, named as given (:class:`EpisodeRecorder`).
    """

    env_id: str
    algorithm: str = "dqn"
    latr: LATRConfig | None = None
    seed: int = 0
    episodes: int = 750
    dqn: DQNSettings = field(default_factory=DQNSettings)
    algo_kwargs: dict[str, Any] = field(default_factory=dict)
    tensorboard: bool = True
    save_agent: bool = True
    env_kwargs: dict[str, Any] = field(default_factory=dict)
    info_keys: tuple[str, ...] = ()


def info_value(info: dict[str, Any], key: str) -> float | int | str:
    """The number at ``key`` of an env's ``info`` for a CSV cell; ``""`` where there is none.

    ``key`` may name a nested entry with dots (``"stroke.oracle_reward"`` reads
    ``info["stroke"]["oracle_reward"]``). Booleans become 0 / 1; anything that is not a finite
    number or a bool (a missing key, an array, a string) gives an empty cell.
    """
    value: Any = info
    for part in key.split("."):
        if not isinstance(value, dict) or part not in value:
            return ""
        value = value[part]
    if isinstance(value, bool | np.bool_):
        return int(value)
    if isinstance(value, int | float | np.integer | np.floating) and math.isfinite(value):
        return value.item() if isinstance(value, np.generic) else value
    return ""


class EpisodeRecorder(BaseCallback):
    """Records reward, length, success and time of every finished episode.

    Args:
        info_keys: entries of the env's ``info`` at the episode's last frame to record too, one
            column each named as the key (:func:`info_value`: dots reach nested entries).
    """

    def __init__(self, info_keys: Sequence[str] = ()) -> None:
        super().__init__()
        self.info_keys = tuple(info_keys)
        self.rows: list[dict[str, Any]] = []
        self.t0 = time.perf_counter()
        self._ret = 0.0
        self._len = 0

    def _on_step(self) -> bool:
        self._ret += float(self.locals["rewards"][0])
        self._len += 1
        if self.locals["dones"][0]:
            info = self.locals["infos"][0]
            success = info.get("is_success")
            self.rows.append(
                {
                    "episode": len(self.rows) + 1,
                    "reward": self._ret,
                    "length": self._len,
                    "success": "" if success is None else int(bool(success)),
                    "timesteps": self.num_timesteps,
                    "wall_time": round(time.perf_counter() - self.t0, 3),
                    **{key: info_value(info, key) for key in self.info_keys},
                }
            )
            self._ret, self._len = 0.0, 0
        return True


def check_env_id(env_id: str) -> None:
    """Raise :class:`LATRError` naming the registered ids if ``env_id`` is unknown."""
    if env_id not in gym.registry:
        ours = sorted(k for k in gym.registry if k.startswith("latr/"))
        raise LATRError(
            f"unknown environment id {env_id!r}; this project's: {', '.join(ours)} "
            f"(any registered Gymnasium id works, e.g. CartPole-v1)"
        )


def check_algorithm(algorithm: str, action_space: spaces.Space[Any], env_id: str = "") -> None:
    """Raise :class:`LATRError` unless ``algorithm`` is known and acts in ``action_space``.

    The error names the algorithms that fit the space (dqn, qrdqn for Discrete actions; ddpg,
    sac, td3 for Box actions).
    """
    algorithm_class(algorithm)  # an unknown name: the error lists the valid ones
    kind = ACTION_SPACES.get(algorithm.lower())
    if kind is None or isinstance(action_space, kind):
        return
    fits = [
        a
        for a, k in sorted(ACTION_SPACES.items())
        if a in ALGORITHMS and isinstance(action_space, k)
    ]
    raise LATRError(
        f"algorithm {algorithm!r} needs a {kind.__name__} action space, "
        f"{env_id or 'the environment'} has {action_space}; valid for it: "
        + (", ".join(fits) if fits else "none of " + ", ".join(sorted(ALGORITHMS)))
    )


def build_model(spec: TrainSpec, env: gym.Env, teacher: Teacher | None) -> OffPolicyAlgorithm:
    """The SB3 model of ``spec``: plain, or its LATR version with ``teacher``."""
    check_algorithm(spec.algorithm, env.action_space, spec.env_id)
    is_dqn = spec.algorithm.lower() == "dqn"
    base = algorithm_class(spec.algorithm)
    if is_dqn and spec.dqn.double:
        from latr.learners.double_dqn import DoubleDQN

        base = DoubleDQN
    kwargs = spec.dqn.sb3_kwargs(spec.seed) if is_dqn else {"seed": spec.seed, "verbose": 0}
    kwargs.update(spec.algo_kwargs)
    if spec.latr is None:
        if teacher is not None:
            raise LATRError("a teacher was given for a plain (non-LATR) run")
        return base("MlpPolicy", env, **kwargs)
    return latr_class(base)("MlpPolicy", env, latr_config=spec.latr, teacher=teacher, **kwargs)


def run_training(
    spec: TrainSpec,
    out_dir: str | Path,
    teacher: Teacher | None = None,
    on_episode: Callable[[int], None] | None = None,
) -> dict[str, Any]:
    """Train one run and write its directory; returns the summary (also ``summary.json``).

    Args:
        spec: what to train.
        out_dir: the run directory (created; it must not hold a run already).
        teacher: LATR's teacher (required when ``spec.latr`` is set, unless teaching is meant
            never to happen).
        on_episode: called with the number of finished episodes (progress display).

    Raises:
        LATRError: a bad setting (nothing is created then).
        OutputError: ``out_dir`` cannot be written, or it already holds a run.
    """
    check_env_id(spec.env_id)
    out = Path(out_dir)
    check_run_dir(out, what="run directory", hint="remove it, or choose another directory")
    torch.set_num_threads(1)
    clash = [k for k in spec.info_keys if k in (*EPISODE_COLUMNS, *LATER_COLUMNS)]
    if clash:
        raise LATRError(f"info_keys {clash} clash with the columns of episodes.csv")
    env = gym.make(spec.env_id, **spec.env_kwargs)
    model = build_model(spec, env, teacher)
    watch = getattr(teacher, "watch", None)
    if callable(watch):  # a teacher with a live view of the training (the browser console)
        watch(model)
    out.mkdir(parents=True, exist_ok=True)
    if spec.tensorboard:
        from stable_baselines3.common.logger import configure

        model.set_logger(configure(str(out / "tb"), ["tensorboard"]))
    recorder = EpisodeRecorder(spec.info_keys)
    t0 = time.perf_counter()
    learn_episodes(model, spec.episodes, callback=recorder, on_episode=on_episode, log_interval=10)
    wall = time.perf_counter() - t0
    rows = recorder.rows
    if isinstance(model, LATRMixin):
        for row, rec in zip(rows, model.latr.history, strict=True):
            row.update(
                requested=int(rec.requested),
                taught=int(rec.taught),
                n_demo=rec.n_demo,
                demo_transitions=rec.demo_transitions,
                estimator_score=_fmt(rec.estimator_score),
                demo_accuracy=_fmt(rec.demo_accuracy),
                demo_updates=rec.demo_updates,
                demo_mse=_fmt(rec.demo_mse),
                demo_clipped=_fmt(rec.demo_clipped),
                demo_return=_fmt(rec.demo_return),
            )
    write_text_atomic(out / "episodes.csv", episodes_csv(rows, spec.info_keys))
    if isinstance(model, LATRMixin):
        write_text_atomic(out / TEACHINGS_CSV, teachings_csv(model.latr.events))
    if spec.save_agent:
        save_agent(model, out / "agent")
    rewards = np.array([r["reward"] for r in rows], dtype=float)
    successes = [r["success"] for r in rows if r["success"] != ""]
    summary: dict[str, Any] = {
        "env_id": spec.env_id,
        "algorithm": spec.algorithm,
        "latr": None if spec.latr is None else spec.latr.to_dict(),
        "seed": spec.seed,
        "episodes": len(rows),
        "timesteps": int(model.num_timesteps),
        "updates": int(getattr(model, "_n_updates", 0)),
        "wall_time_s": round(wall, 2),
        "mean_reward": float(rewards.mean()) if len(rows) else math.nan,
        "success_rate": float(np.mean(successes)) if successes else None,
        "requests": model.latr.n_requests if isinstance(model, LATRMixin) else 0,
        "taught": model.latr.n_taught if isinstance(model, LATRMixin) else 0,
        "teaching_seconds": (
            round(model.latr.teaching_seconds, 3) if isinstance(model, LATRMixin) else 0.0
        ),
        "dqn": asdict(spec.dqn) if spec.algorithm.lower() == "dqn" else None,
        "teacher": describe_teacher(teacher),
        "info_keys": list(spec.info_keys),
    }
    write_text_atomic(out / "summary.json", json.dumps(summary, indent=2))
    env.close()
    return summary


def describe_teacher(teacher: Teacher | None) -> dict[str, Any] | None:
    """Provenance of a teacher for ``summary.json``: its class, its file and hash if any.

    A teacher with a ``describe() -> dict`` method (its settings, a log of its teachings) adds
    that under ``"details"``.
    """
    if teacher is None:
        return None
    desc: dict[str, Any] = {"class": type(teacher).__name__}
    describe = getattr(teacher, "describe", None)
    if callable(describe):
        desc["details"] = describe()
    path = getattr(teacher, "path", None)
    if path is not None and Path(path).is_file():
        import hashlib

        desc["path"] = str(path)
        desc["sha256"] = hashlib.sha256(Path(path).read_bytes()).hexdigest()
    return desc


def _fmt(x: float | None) -> str | float:
    return "" if x is None or (isinstance(x, float) and math.isnan(x)) else round(x, 4)


def episodes_csv(rows: list[dict[str, Any]], extra: Sequence[str] = ()) -> str:
    """The text of ``episodes.csv`` for recorded rows, with the ``extra`` columns last."""
    return csv_text(rows, (*EPISODE_COLUMNS, *LATER_COLUMNS, *extra))


def read_episodes(
    path: str | Path, required: Sequence[str] = EPISODE_COLUMNS
) -> dict[str, np.ndarray]:
    """Columns of an ``episodes.csv`` as float arrays (empty cells -> NaN).

    Args:
        path: the file, or the run directory holding it.
        required: columns the file must have (default: all of :data:`EPISODE_COLUMNS`).

    Raises:
        FileNotFoundError: no such file.
        ValueError: the file is not a CSV of numbers with the ``required`` columns (the message
            names the file, and the line and column of a bad cell).
    """
    path = Path(path)
    if path.is_dir():
        path = path / "episodes.csv"
    if not path.is_file():
        raise FileNotFoundError(f"no episodes.csv at {path}; is this a run directory?")
    try:
        with path.open(newline="", encoding="utf-8") as f:
            reader = csv.DictReader(f)
            header = list(reader.fieldnames or [])
            missing = [c for c in required if c not in header]
            if missing:
                raise ValueError(
                    f"{path} lacks the column(s) {', '.join(missing)} (it has: "
                    f"{', '.join(header) or 'none'}; an episodes.csv has: "
                    f"{', '.join(EPISODE_COLUMNS)})"
                )
            cols: dict[str, list[float]] = {k: [] for k in header}
            for row in reader:
                if None in row or None in row.values():
                    raise ValueError(f"{path}, line {reader.line_num}: not {len(header)} cells")
                for k in header:
                    cell = row[k]
                    try:
                        cols[k].append(float(cell) if cell != "" else math.nan)
                    except ValueError:
                        raise ValueError(
                            f"{path}, line {reader.line_num}, column {k}: {cell!r} is not a number"
                        ) from None
    except UnicodeDecodeError as err:
        raise ValueError(f"{path} is not a text file ({err.reason})") from err
    except csv.Error as err:
        raise ValueError(f"{path} is not a CSV file ({err})") from err
    if not header or not cols[header[0]]:
        raise ValueError(f"{path} holds no episodes")
    return {k: np.array(v) for k, v in cols.items()}


TEACHINGS_CSV = "teachings.csv"
"""A LATR run's teaching log: one row per request (episode, outcome, transitions, return,
source, seconds of the teacher's time)."""
TEACHING_COLUMNS = ("episode", "outcome", "transitions", "demo_return", "source", "seconds")
"""Columns of ``teachings.csv`` (the fields of ``TeachingEvent``)."""


def teachings_csv(events: Sequence[Any]) -> str:
    """``teachings.csv`` of a run's teaching events (``TeachingEvent``; NaN written empty)."""
    rows = [
        {
            "episode": ev.episode,
            "outcome": ev.outcome,
            "transitions": ev.transitions,
            "demo_return": _fmt(ev.demo_return),
            "source": ev.source,
            "seconds": _fmt(ev.seconds),
        }
        for ev in events
    ]
    return csv_text(rows, TEACHING_COLUMNS)
