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


def reproduce(
    out: str | Path,
    settings: PendulumSettings | None = None,
    workers: int | None = None,
    show_progress: bool = True,
) -> Path:
    """Run (or resume) the sweep and write Fig. 3 and Table I into ``out``.

    Args:
        out: output directory.
        settings: the sweep (default: the paper's).
        workers: parallel processes, >= 1 (default: the number of CPUs).
        show_progress: draw rich progress bars.

    Raises:
        ValueError: bad ``workers``; ``out`` cannot be written, or holds another sweep or a
            corrupt ``settings.json``. Nothing is written then.
    """
    settings = settings or PendulumSettings()
    out = Path(out)
    workers = sweep.check_workers(workers)
    check_writable_dir(out)
    # The teacher is part of the experiment: a sweep resumes only with the same record.
    wanted = {
        **settings.to_dict(),
        "teacher_sha256": teacher_sha256(),
        "warmup_actions": WARMUP_ACTIONS,
    }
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
    )
    write_results(out, settings)
    return out


def _finished_line(key: sweep.RunKey, summary: dict[str, Any]) -> str:
    return (
        f"{key.algo} seed {key.seed}: success {summary['success_rate']:.3f}, "
        f"requests {summary['requests']}, {summary['wall_time_s'] / 60:.1f} min"
    )


__all__ = ["reproduce", "teacher_sha256"]
