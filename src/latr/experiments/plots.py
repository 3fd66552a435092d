"""Figures of one training run (``latr plot RUN_DIR``)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from latr.experiments.figures import check_figure_path, save_figure, subplots
from latr.experiments.runner import read_episodes


def plot_run(run_dir: str | Path, out: str | Path | None = None, smooth: int = 10) -> Path:
    """Reward (moving average), teaching requests, N_demo and estimator accuracy per episode.

    Args:
        run_dir: a run directory (with ``episodes.csv``).
        out: figure path, format by its suffix (default ``run_dir/run.png``).
        smooth: moving-average window [episodes].

    Raises:
        FileNotFoundError: no ``episodes.csv`` in ``run_dir``.
        ValueError: a corrupt ``episodes.csv``, or a figure path that cannot be written.
    """
    from latr.experiments.sweep import moving_average

    run_dir = Path(run_dir)
    path = Path(out) if out is not None else run_dir / "run.png"
    check_figure_path(path, "--out" if out is not None else "figure")
    cols = read_episodes(run_dir)
    ep = cols["episode"]
    latr = "requested" in cols and not np.all(np.isnan(cols["requested"]))
    fig, axes = subplots(3 if latr else 1, 1, figsize=(9, 8 if latr else 3.5), sharex=True)
    axes = np.atleast_1d(axes)
    axes[0].plot(ep, cols["reward"], ".", ms=2, alpha=0.4, label="episode reward")
    axes[0].plot(
        ep, moving_average(cols["reward"], smooth), lw=2, label=f"moving average ({smooth})"
    )
    axes[0].set(ylabel="reward", title=f"{run_dir}")
    axes[0].legend(loc="lower right")
    if latr:
        axes[1].plot(ep, np.nancumsum(cols["requested"]), label="teaching requests (cumulative)")
        axes[1].plot(ep, cols["n_demo"], label="N_demo", alpha=0.7)
        axes[1].legend(loc="upper left")
        axes[2].plot(ep, cols["estimator_score"], label="estimator, held-out replay")
        if not np.all(np.isnan(cols["demo_accuracy"])):
            axes[2].plot(ep, cols["demo_accuracy"], label="estimator, demonstration labels")
        axes[2].set(ylabel="accuracy / R²", ylim=(0, 1.02))
        axes[2].legend(loc="lower right")
    axes[-1].set(xlabel="episode")
    for ax in axes:
        ax.grid(alpha=0.3)
    fig.tight_layout()
    save_figure(fig, path, dpi=110)
    return path
