"""A sweep's runs on the fast backend: batches of runs in lockstep, one batch per process.

:mod:`latr.learners.fast` advances many runs together; this module turns a sweep's pending runs
into a few batches (each process one, runs of every algorithm mixed so that the batches cost
alike), and writes each finished run's directory in the layout of
:func:`latr.experiments.runner.run_training` (``episodes.csv``, ``teachings.csv``,
``summary.json`` with ``"backend": "fast"``; no ``agent/``: the fast backend saves no SB3
model). A batch is written when all its runs are done; an interrupted batch is redone.
"""

from __future__ import annotations

import json
import math
import multiprocessing as mp
import time
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import asdict
from pathlib import Path
from typing import Any

import numpy as np

from latr.core.loop import EpisodeRecord
from latr.core.teacher import Teacher
from latr.experiments.files import write_text_atomic
from latr.experiments.runner import (
    TEACHINGS_CSV,
    DQNSettings,
    TrainSpec,
    describe_teacher,
    episodes_csv,
    teachings_csv,
)
from latr.learners.errors import LATRError

BATCH_RUNS = 20
"""Most runs of one batch: the fast backend's best throughput here (``latr bench --sweep``)."""


def dqn_params(d: DQNSettings) -> Any:
    """The fast backend's DQN for ``DQNSettings`` (one update per frame only).

    Raises:
        LATRError: settings the fast backend does not run (several updates or frames per
            training step).
    """
    from latr.learners.fast import DQNParams

    if d.n_steps != 1:
        raise LATRError(
            f"the fast backend makes one-step updates, got n_steps={d.n_steps}; use the SB3 backend"
        )
    if d.train_freq != 1 or d.gradient_steps != 1:
        raise LATRError(
            "the fast backend makes one update per frame (train_freq = gradient_steps = 1), "
            f"got train_freq={d.train_freq}, gradient_steps={d.gradient_steps}; use the SB3 "
            "backend"
        )
    return DQNParams(
        net_arch=d.net_arch,
        activation=d.activation,
        gamma=d.gamma,
        epsilon=d.epsilon,
        learning_rate=d.learning_rate,
        batch_size=d.batch_size,
        learning_starts=d.learning_starts,
        target_update_interval=d.target_update_interval,
        double=d.double,
    )


def batches(todo: Sequence[Any], workers: int, most: int = BATCH_RUNS) -> list[list[Any]]:
    """``todo`` dealt into at least ``workers`` batches of at most ``most`` runs.

    The runs are ordered by algorithm (``.algo``, where they have one) and dealt round-robin,
    so that every batch gets its share of each algorithm (LATR's runs make many more updates
    than DQN's).
    """
    n = max(min(workers, len(todo)), math.ceil(len(todo) / most)) if todo else 0
    ordered = sorted(todo, key=lambda k: str(getattr(k, "algo", "")))  # stable: seeds keep order
    return [ordered[i::n] for i in range(n)]


def run_batch(
    specs: Sequence[TrainSpec],
    dirs: Sequence[str | Path],
    teachers: Sequence[Teacher | None],
    on_episode: Callable[[int, int], None] | None = None,
) -> list[dict[str, Any]]:
    """Train ``specs`` together on the fast backend; write each run's directory.

    Args:
        specs: the runs (one env id, one DQN for all; each its seed and LATR config).
        dirs: each run's directory (created).
        teachers: each run's teacher (None for plain DQN).
        on_episode: called with (run index, finished episodes).

    Returns:
        Each run's summary (also its ``summary.json``).
    """
    import gymnasium as gym
    import torch

    from latr.learners.fast import FastDQN, RunSpec

    torch.set_num_threads(1)
    first = specs[0]
    if any(s.env_id != first.env_id or s.dqn != first.dqn for s in specs):
        raise LATRError("a batch of the fast backend shares one env id and one DQN")
    if any(s.episodes != first.episodes for s in specs):
        raise LATRError("a batch of the fast backend plays the same episodes in every run")
    env = gym.make(first.env_id, **first.env_kwargs)
    horizon = first.episodes * int(getattr(env.unwrapped, "max_episode_steps", 0) or 0)
    if horizon < 1 or horizon > first.dqn.buffer_size:
        raise LATRError(
            f"the fast backend keeps every frame: it needs an env with a time limit and a "
            f"buffer_size of at least episodes x that limit ({horizon}), got "
            f"{first.dqn.buffer_size}"
        )
    runs = [RunSpec(s.seed, s.latr, t) for s, t in zip(specs, teachers, strict=True)]
    batch = FastDQN(
        lambda: gym.make(first.env_id, **first.env_kwargs), runs, dqn_params(first.dqn), horizon
    )
    t0 = time.perf_counter()
    walls: list[list[float]] = [[] for _ in runs]

    def seen(r: int, rec: EpisodeRecord) -> None:
        walls[r].append(round(time.perf_counter() - t0, 3))
        if on_episode is not None:
            on_episode(r, rec.episode)

    batch.learn_episodes(first.episodes, on_episode=seen)
    wall = time.perf_counter() - t0
    out = []
    for r, (spec, d) in enumerate(zip(specs, dirs, strict=True)):
        out.append(_write_run(spec, Path(d), batch, r, walls[r], wall, teachers[r]))
    return out


def _write_run(
    spec: TrainSpec,
    out: Path,
    batch: Any,
    r: int,
    walls: list[float],
    wall: float,
    teacher: Teacher | None,
) -> dict[str, Any]:
    """One run's ``episodes.csv``, ``teachings.csv`` and ``summary.json``."""
    loop = batch.loops[r]
    records: list[EpisodeRecord] = batch.episodes[r]
    rows = []
    for rec, t in zip(records, walls, strict=True):
        row: dict[str, Any] = {
            "episode": rec.episode,
            "reward": rec.reward,
            "length": rec.length,
            "success": "" if rec.success is None else int(rec.success),
            "timesteps": rec.timesteps,
            "wall_time": t,
        }
        if loop is not None:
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
        rows.append(row)
    out.mkdir(parents=True, exist_ok=True)
    write_text_atomic(out / "episodes.csv", episodes_csv(rows))
    if loop is not None:
        write_text_atomic(out / TEACHINGS_CSV, teachings_csv(loop.events))
    rewards = np.array([rec.reward for rec in records], dtype=float)
    successes = [rec.success for rec in records if rec.success is not None]
    summary: dict[str, Any] = {
        "env_id": spec.env_id,
        "algorithm": spec.algorithm,
        "latr": None if spec.latr is None else spec.latr.to_dict(),
        "seed": spec.seed,
        "episodes": len(records),
        "timesteps": int(batch.timesteps[r]),
        "updates": int(batch.updates[r]),
        "wall_time_s": round(wall, 2),
        "mean_reward": float(rewards.mean()) if len(records) else math.nan,
        "success_rate": float(np.mean(successes)) if successes else None,
        "requests": loop.n_requests if loop is not None else 0,
        "taught": loop.n_taught if loop is not None else 0,
        "teaching_seconds": round(loop.teaching_seconds, 3) if loop is not None else 0.0,
        "dqn": asdict(spec.dqn),
        "teacher": describe_teacher(teacher),
        "info_keys": [],
        "backend": "fast",
        "batch_runs": batch.n_runs,
    }
    write_text_atomic(out / "summary.json", json.dumps(summary, indent=2))
    return summary


def _fmt(x: float | None) -> str | float:
    """A float cell of ``episodes.csv`` as ``run_training`` writes it (empty for None / NaN)."""
    return "" if x is None or (isinstance(x, float) and math.isnan(x)) else round(x, 4)


def run_batches(
    jobs: Sequence[Any],
    worker: Callable[..., list[tuple[Any, dict[str, Any]]]],
    args: tuple[Any, ...],
    workers: int,
    report: Callable[[Any, dict[str, Any]], None],
) -> None:
    """Run ``worker(batch, *args)`` for each batch of ``jobs`` in spawned processes.

    ``report(key, summary)`` is called for every finished run. A worker's error is re-raised.
    """
    ctx = mp.get_context("spawn")
    with ProcessPoolExecutor(max_workers=max(1, min(workers, len(jobs))), mp_context=ctx) as pool:
        futures = [pool.submit(worker, batch, *args) for batch in jobs]
        for fut in as_completed(futures):
            for key, summary in fut.result():
                report(key, summary)


__all__ = ["BATCH_RUNS", "batches", "dqn_params", "run_batch", "run_batches"]
