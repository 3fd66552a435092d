"""The inverted-pendulum sweep of paper IV-A: its runs, in parallel and resumable.

LATR's teacher is the shipped record of a trained expert
(:func:`latr.teachers.recorded.default_pendulum_teacher`); its SHA-256 is part of the sweep's
settings. Output directory layout::

    DIR/settings.json                    the settings of the sweep
    DIR/runs/<algo>/seed<N>/             one run (see latr.experiments.runner), resumable
    DIR/fig3.png, DIR/table1.*           the results (latr.experiments.pendulum_results)

Runs go to parallel worker processes; a finished run is saved at once and skipped when the
command is run again, so an interrupted reproduction resumes where it stopped. A run that was
interrupted (its directory lacks ``summary.json``) is redone from an empty directory.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from latr.experiments import sweep
from latr.experiments.files import check_writable_dir
from latr.experiments.pendulum_results import ENV_ID, PendulumSettings, RunKey, write_results
from latr.experiments.runner import TrainSpec
from latr.experiments.sweep import WARMUP_ACTIONS


def teacher_sha256() -> str:
    """SHA-256 of the shipped expert record that teaches the pendulum."""
    import hashlib

    from latr.teachers.recorded import default_pendulum_demos_path

    return hashlib.sha256(default_pendulum_demos_path().read_bytes()).hexdigest()


def _run_worker(
    key: RunKey, settings: PendulumSettings, out: str, progress: Any | None
) -> dict[str, Any]:
    """Worker process body: one run of the sweep."""
    from latr.experiments.runner import run_training
    from latr.teachers.recorded import default_pendulum_teacher

    ir = key.ir
    spec = TrainSpec(
        env_id=ENV_ID,
        algorithm="dqn",
        latr=None if ir is None else settings.latr_config(ir, key.seed),
        seed=key.seed,
        episodes=settings.episodes,
        dqn=settings.dqn,
    )
    teacher = None if ir is None else default_pendulum_teacher()

    def report(n: int) -> None:
        if progress is not None:
            progress.put((key.algo, key.seed, n))

    run_dir = sweep.fresh_run_dir(key, Path(out))  # an interrupted attempt starts again
    return run_training(spec, run_dir, teacher=teacher, on_episode=report)


BACKENDS = ("sb3", "fast", "ray")
"""Who trains the runs: the SB3 backend (one run per process of the standard library's pool),
the fast backend (:mod:`latr.learners.fast`, batches of runs in lockstep), or the SB3 backend's
runs as Ray tasks (a local Ray instance, or a cluster's ``address``: the same runs, the same
results and layout, so a sweep begun on ``sb3`` resumes on ``ray`` and back)."""


def _run_batch_worker(
    keys: list[RunKey], settings: PendulumSettings, out: str, show_progress: bool = False
) -> list[tuple[RunKey, dict[str, Any]]]:
    """Worker process body of the fast backend: one batch of the sweep's runs.

    With ``show_progress`` it prints a line each time every run of the batch has played
    another tenth of its episodes.
    """
    import time

    from latr.experiments.fast_sweep import run_batch
    from latr.teachers.recorded import default_pendulum_teacher

    specs = [
        TrainSpec(
            env_id=ENV_ID,
            algorithm="dqn",
            latr=None if k.ir is None else settings.latr_config(k.ir, k.seed),
            seed=k.seed,
            episodes=settings.episodes,
            dqn=settings.dqn,
        )
        for k in keys
    ]
    teachers = [None if k.ir is None else default_pendulum_teacher() for k in keys]
    dirs = [sweep.fresh_run_dir(k, Path(out)) for k in keys]
    played = [0] * len(keys)
    step, shown, t0 = max(1, settings.episodes // 10), [0], time.perf_counter()
    name = f"batch of {', '.join(f'{k.algo}/{k.seed}' for k in keys[:3])}, ..."

    def seen(r: int, n: int) -> None:
        played[r] = n
        if show_progress and min(played) >= shown[0] + step:
            shown[0] = min(played) - min(played) % step
            minutes = (time.perf_counter() - t0) / 60
            print(
                f"  {name}: {shown[0]}/{settings.episodes} episodes, {minutes:.1f} min", flush=True
            )

    return list(zip(keys, run_batch(specs, dirs, teachers, seen), strict=True))


def reproduce(
    out: str | Path,
    settings: PendulumSettings | None = None,
    workers: int | None = None,
    show_progress: bool = True,
    backend: str = "sb3",
    address: str | None = None,
) -> Path:
    """Run (or resume) the sweep and write Fig. 3 and Table I into ``out``.

    Args:
        out: output directory.
        settings: the sweep (default: the paper's).
        workers: parallel processes, >= 1 (default: the number of CPUs).
        show_progress: draw rich progress bars (the fast backend: one line per finished run).
        backend: ``"sb3"`` (default), ``"fast"`` or ``"ray"`` (:data:`BACKENDS`); a sweep
            begun on ``fast`` resumes only on it (``settings.json`` names it).
        address: with ``"ray"``: a running Ray cluster's address (None: a local instance of
            ``workers`` CPUs); its nodes must all see ``out``.

    Raises:
        ValueError: bad ``workers``; ``out`` cannot be written, or holds another sweep or a
            corrupt ``settings.json``. Nothing is written then.
    """
    settings = settings or PendulumSettings()
    out = Path(out)
    workers = sweep.check_workers(workers)
    if backend not in BACKENDS:
        raise ValueError(f"unknown backend {backend!r}; valid: {', '.join(BACKENDS)}")
    if backend == "fast":
        from latr.experiments.fast_sweep import dqn_params

        dqn_params(settings.dqn)  # refuses what the fast backend does not run
    check_writable_dir(out)
    # The teacher is part of the experiment: a sweep resumes only with the same record.
    wanted = {
        **settings.to_dict(),
        "teacher_sha256": teacher_sha256(),
        "warmup_actions": WARMUP_ACTIONS,
    }
    if backend == "fast":
        wanted["backend"] = backend
        _reproduce_fast(out, settings, wanted, workers, show_progress)
        write_results(out, settings)
        return out
    sweep.claim_and_run(
        out,
        wanted,
        "a sweep with other settings or another teacher record",
        settings.runs(),
        _run_worker,
        (settings,),
        settings.episodes,
        workers,
        show_progress,
        _finished_line,
        cluster=(address or "local") if backend == "ray" else None,
    )
    write_results(out, settings)
    return out


def _reproduce_fast(
    out: Path,
    settings: PendulumSettings,
    wanted: dict[str, Any],
    workers: int,
    show_progress: bool,
) -> None:
    """Claim ``out``, then train its pending runs in batches on the fast backend."""
    from latr.experiments.fast_sweep import batches, run_batches

    sweep.claim_settings(out, wanted, "a sweep with other settings, teacher or backend")
    todo = sweep.pending_runs(settings.runs(), out)
    done = 0

    def report(key: RunKey, summary: dict[str, Any]) -> None:
        nonlocal done
        done += 1
        if show_progress:
            print(f"[{done}/{len(todo)}] {_finished_line(key, summary)} -> {key.directory(out)}")

    if todo:
        jobs = batches(todo, workers)
        if show_progress:
            sizes = ", ".join(str(len(b)) for b in jobs)
            print(f"{len(todo)} runs in {len(jobs)} batches of {sizes} runs (fast backend)")
        args = (settings, str(out), show_progress)
        run_batches(jobs, _run_batch_worker, args, workers, report)


def _finished_line(key: sweep.RunKey, summary: dict[str, Any]) -> str:
    return (
        f"{key.algo} seed {key.seed}: success {summary['success_rate']:.3f}, "
        f"requests {summary['requests']}, {summary['wall_time_s'] / 60:.1f} min"
    )


__all__ = ["BACKENDS", "reproduce", "teacher_sha256"]
