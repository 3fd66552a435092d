"""What the reproductions share: run keys, settings file, process pool, reward curves.

The process pool shows progress bars; the curves are smoothed per run, then averaged.

A sweep directory holds ``settings.json`` (what the sweep is; a resume must match it) and one run
directory per :class:`RunKey` (``runs/<algo>/seed<N>/``, see :mod:`latr.experiments.runner`).
A run whose directory has ``summary.json`` is finished and is skipped on a resume; an
interrupted one is redone from an empty directory (:func:`fresh_run_dir`).
"""

from __future__ import annotations

import json
import multiprocessing as mp
import os
import queue
import shutil
from collections.abc import Callable, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from dataclasses import dataclass
from pathlib import Path
from typing import Any, TypeVar

import numpy as np

from latr.experiments.files import read_json, read_json_object, write_text_atomic

WARMUP_ACTIONS = (
    "uniformly random for the first dqn.learning_starts frames (SB3's warm-up, DQN and LATR "
    "alike), epsilon-greedy with dqn.epsilon after"
)
"""How the runs act during SB3's warm-up, stated in every sweep's ``settings.json``."""


@dataclass(frozen=True)
class RunKey:
    """One run of a sweep: an algorithm's name and a seed."""

    algo: str
    seed: int

    def directory(self, out: Path) -> Path:
        """The run's directory under the sweep's ``out``."""
        return out / "runs" / self.algo / f"seed{self.seed}"


def check_workers(workers: int | None) -> int:
    """``workers`` checked (an integer >= 1), or the number of CPUs for None.

    Raises:
        ValueError: anything else.
    """
    if workers is None:
        return os.cpu_count() or 1
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise ValueError(f"workers must be an integer >= 1 (or None: one per CPU), got {workers!r}")
    return workers


def claim_settings(out: Path, wanted: dict[str, Any], mismatch: str) -> None:
    """Write ``out/settings.json``, or check that the one there is ``wanted``.

    Args:
        out: the sweep directory (created if needed).
        wanted: the JSON-able settings.
        mismatch: what the error says ``out`` holds when they differ (e.g. "a sweep with other
            settings").

    Raises:
        ValueError: ``out`` holds another sweep, or a ``settings.json`` that is not JSON.
    """
    settings_file = out / "settings.json"
    if os.path.lexists(settings_file):
        old = read_json_object(settings_file)
        if old != json.loads(json.dumps(wanted)):
            raise ValueError(
                f"{out} holds {mismatch} ({settings_file}); choose another --out or remove it"
            )
    else:
        out.mkdir(parents=True, exist_ok=True)
        write_text_atomic(settings_file, json.dumps(wanted, indent=2))


def sweep_experiment(path: str | Path) -> str | None:
    """The ``experiment`` entry of the sweep's ``settings.json`` in ``path`` (e.g. "hacksaw").

    None where there is no such file, it is not a JSON object or has no such entry (the
    pendulum's sweeps have none).
    """
    file = Path(path) / "settings.json"
    if not file.is_file():
        return None
    try:
        d = read_json(file)
    except ValueError:
        return None
    value = d.get("experiment") if isinstance(d, dict) else None
    return value if isinstance(value, str) else None


K = TypeVar("K", bound=RunKey)


def pending_runs(runs: Sequence[K], out: Path) -> list[K]:
    """The runs of ``runs`` that have no ``summary.json`` yet under ``out``."""
    return [k for k in runs if not (k.directory(out) / "summary.json").exists()]


def finished_runs(
    runs: Sequence[K], out: Path
) -> dict[str, list[tuple[int, dict[str, np.ndarray]]]]:
    """Per algorithm, ``(seed, episode columns)`` of each run of ``runs`` finished under ``out``."""
    from latr.experiments.runner import read_episodes

    res: dict[str, list[tuple[int, dict[str, np.ndarray]]]] = {}
    for key in runs:
        d = key.directory(out)
        if (d / "summary.json").exists():
            res.setdefault(key.algo, []).append((key.seed, read_episodes(d)))
    return res


def fresh_run_dir(key: RunKey, out: Path) -> Path:
    """The run's directory, emptied of an interrupted attempt (in a worker, before the run)."""
    run_dir = key.directory(out)
    if run_dir.exists():
        shutil.rmtree(run_dir)
    return run_dir


Worker = Callable[..., dict[str, Any]]
"""A module-level function ``worker(key, *args, out: str, progress) -> summary`` that trains
one run; ``progress`` (a queue or None) takes ``(algo, seed, finished_episodes)``."""


def claim_and_run(
    out: Path,
    wanted: dict[str, Any],
    mismatch: str,
    runs: Sequence[RunKey],
    worker: Worker,
    args: tuple[Any, ...],
    episodes: int,
    workers: int,
    show_progress: bool,
    finished_line: Callable[[RunKey, dict[str, Any]], str],
    cluster: str | None = None,
) -> int:
    """A sweep's common course: claim ``out`` for ``wanted``, then run what is not finished.

    :func:`claim_settings` (a resumed sweep must have the same settings), then
    :func:`run_all` on the runs of ``runs`` without a ``summary.json`` (on ``cluster``: see
    :func:`run_all`).

    Returns:
        The number of runs made now.
    """
    claim_settings(out, wanted, mismatch)
    todo = pending_runs(runs, out)
    if todo:
        run_all(todo, worker, args, out, episodes, workers, show_progress, finished_line, cluster)
    return len(todo)


def run_all(
    todo: Sequence[RunKey],
    worker: Worker,
    args: tuple[Any, ...],
    out: Path,
    episodes: int,
    workers: int,
    show_progress: bool,
    finished_line: Callable[[RunKey, dict[str, Any]], str],
    cluster: str | None = None,
) -> None:
    """Run ``todo`` in a pool of ``workers`` spawned processes with progress bars.

    Args:
        todo: the runs.
        worker: trains one run (see :data:`Worker`), called as ``worker(key, *args, str(out),
            queue)``.
        args: the worker's arguments after the key (picklable).
        out: the sweep directory.
        episodes: episodes per run (the bars' length).
        workers: processes (at most one per run); on a new local Ray instance, its CPUs.
        show_progress: draw the bars, and print one line per finished run.
        finished_line: the line printed for a finished run, from its summary.
        cluster: None: the standard library's process pool; ``"local"``: a local Ray instance
            started for the sweep; else the address of a running Ray cluster (``ray.init``'s
            ``address``, e.g. ``"auto"`` or ``"ray://host:10001"``), whose nodes must all see
            ``out``. Each run is one Ray task of one CPU; the results are the same.

    Raises:
        Exception: a worker's error, re-raised.
    """
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TimeElapsedColumn

    columns = ("{task.description}", BarColumn(), MofNCompleteColumn(), TimeElapsedColumn())
    with (
        Progress(*columns, disable=not show_progress) as bar,
        _process_pool(workers, len(todo))
        if cluster is None
        else _ray_pool(cluster, workers) as pool,
    ):
        total = bar.add_task(f"{len(todo)} runs", total=len(todo) * episodes)
        tasks: dict[tuple[str, int], Any] = {}
        done_eps: dict[tuple[str, int], int] = {}
        handles = {pool.submit(worker, k, *args, str(out), pool.queue): k for k in todo}
        pending = list(handles)
        finished_runs = 0
        while pending:
            finished, pending = pool.wait(pending, 0.5)
            while True:
                try:
                    algo, seed, n = pool.queue.get_nowait()
                except queue.Empty:
                    break
                key = (algo, seed)
                if key not in tasks:
                    tasks[key] = bar.add_task(f"  {algo} seed {seed}", total=episodes)
                bar.update(tasks[key], completed=n)
                bar.advance(total, n - done_eps.get(key, 0))
                done_eps[key] = n
            for handle in finished:
                k = handles[handle]
                summary = pool.result(handle)  # re-raises a worker's error
                if (k.algo, k.seed) in tasks:
                    bar.remove_task(tasks.pop((k.algo, k.seed)))
                finished_runs += 1
                if show_progress:  # one line per run: readable in a log file too
                    bar.console.print(
                        f"[{finished_runs}/{len(todo)}] {finished_line(k, summary)} "
                        f"-> {k.directory(out)}"
                    )


class _process_pool:
    """The standard library's process pool (spawned workers) behind :func:`run_all`."""

    def __init__(self, workers: int, n_runs: int) -> None:
        self.ctx = mp.get_context("spawn")
        self.workers = min(workers, n_runs)

    def __enter__(self) -> _process_pool:
        self.manager = self.ctx.Manager()
        self.queue: Any = self.manager.Queue()
        self.pool = ProcessPoolExecutor(max_workers=self.workers, mp_context=self.ctx)
        return self

    def submit(self, fn: Callable[..., Any], *args: Any) -> Future[Any]:
        return self.pool.submit(fn, *args)

    def wait(self, pending: list[Any], timeout: float) -> tuple[list[Any], list[Any]]:
        done, rest = wait(pending, timeout=timeout, return_when=FIRST_COMPLETED)
        return list(done), list(rest)

    def result(self, handle: Future[Any]) -> Any:
        return handle.result()

    def __exit__(self, *exc: Any) -> None:
        self.pool.shutdown(wait=True, cancel_futures=exc[0] is not None)
        self.manager.shutdown()


class _ray_pool:
    """Ray tasks behind :func:`run_all` (``cluster``: ``"local"`` or an address)."""

    def __init__(self, cluster: str, workers: int) -> None:
        self.cluster, self.workers = cluster, workers

    def __enter__(self) -> _ray_pool:
        try:
            import ray
            from ray.util.queue import Queue
        except ImportError as err:  # pragma: no cover - ray is in the dev extra
            raise ValueError(
                "--backend ray needs Ray: pip install 'latr[ray]' (or pip install ray)"
            ) from err
        self.ray = ray
        self.started = not ray.is_initialized()
        if self.started:
            if self.cluster == "local":
                ray.init(num_cpus=self.workers, include_dashboard=False, log_to_driver=False)
            else:
                ray.init(address=self.cluster, log_to_driver=False)
        self.queue: Any = Queue()
        self.remote: dict[Any, Any] = {}
        return self

    def submit(self, fn: Callable[..., Any], *args: Any) -> Any:
        if fn not in self.remote:
            self.remote[fn] = self.ray.remote(num_cpus=1)(fn)
        return self.remote[fn].remote(*args)

    def wait(self, pending: list[Any], timeout: float) -> tuple[list[Any], list[Any]]:
        done, rest = self.ray.wait(pending, num_returns=1, timeout=timeout)
        return list(done), list(rest)

    def result(self, handle: Any) -> Any:
        return self.ray.get(handle)

    def __exit__(self, *exc: Any) -> None:
        self.queue.shutdown()
        if self.started:
            self.ray.shutdown()


def tool_run(
    key: RunKey,
    settings: Any,
    out: str,
    progress: Any | None,
    env_id: str,
    info_keys: tuple[str, ...],
    teacher: Any | None,
) -> dict[str, Any]:
    """Worker body of a tool's reproduction (hacksaw, kanna): one run of LATR or DQN.

    ``settings`` gives ``episodes``, ``dqn``, ``env`` (the environment's config) and
    ``latr_config(seed)``; ``teacher`` teaches the ``latr`` runs. The run goes into a fresh
    directory (an interrupted attempt starts again), its episodes reported to ``progress``.
    """
    from latr.experiments.runner import TrainSpec, run_training

    latr = key.algo == "latr"
    spec = TrainSpec(
        env_id=env_id,
        algorithm="dqn",
        latr=settings.latr_config(key.seed) if latr else None,
        seed=key.seed,
        episodes=settings.episodes,
        dqn=settings.dqn,
        env_kwargs={"config": settings.env},
        info_keys=info_keys,
    )

    def report(n: int) -> None:
        if progress is not None:
            progress.put((key.algo, key.seed, n))

    run_dir = fresh_run_dir(key, Path(out))
    return run_training(spec, run_dir, teacher=teacher if latr else None, on_episode=report)


def moving_average(x: np.ndarray, window: int) -> np.ndarray:
    """Trailing mean over up to ``window`` values, same length as ``x``."""
    c = np.cumsum(np.insert(np.asarray(x, dtype=float), 0, 0.0))
    n = np.arange(1, len(x) + 1)
    lo = np.maximum(0, n - window)
    return (c[n] - c[lo]) / (n - lo)


def plot_reward_band(
    ax: Any,
    runs: Sequence[dict[str, np.ndarray]],
    smooth: int,
    label: str,
    lw: float = 2.0,
    alpha: float = 0.2,
    column: str = "reward",
    scale: float = 1.0,
    color: Any = None,
) -> Any:
    """Mean +- 1 sigma over runs of the moving-average of an episode column; returns the line.

    Args:
        ax: the matplotlib axes.
        runs: the runs' episode columns (:func:`latr.experiments.runner.read_episodes`).
        smooth: moving-average window [episodes], applied per run before the mean.
        label: the line's label.
        lw: line width.
        alpha: opacity of the band.
        column: the column plotted (default the episode reward).
        scale: factor applied to the column (units).
        color: the line's colour (default: the axes' next one).
    """
    n = min(len(r[column]) for r in runs)
    curves = np.stack([moving_average(scale * r[column][:n], smooth) for r in runs])
    mean, sd = curves.mean(axis=0), curves.std(axis=0)
    ep = np.arange(1, n + 1)
    (line,) = ax.plot(ep, mean, lw=lw, label=label, color=color)
    ax.fill_between(ep, mean - sd, mean + sd, color=line.get_color(), alpha=alpha)
    return line


__all__ = [
    "WARMUP_ACTIONS",
    "RunKey",
    "check_workers",
    "claim_settings",
    "fresh_run_dir",
    "moving_average",
    "pending_runs",
    "plot_reward_band",
    "run_all",
    "sweep_experiment",
]
