"""Sensitivity of LATR on the inverted pendulum to the N_demo schedule (N_demo_ini, r_d).

Neither N_demo_ini nor r_d is given by the paper. :func:`sensitivity` runs LATR at one ir for
each pair of a grid, each a resumable sweep of its own
(:func:`latr.experiments.pendulum_sweep.reproduce`), and writes::

    DIR/ndemo<N>_rd<r>/                  the sweep of one grid point
    DIR/sensitivity.md                   requests, success and demonstration updates per point
    DIR/sensitivity.png                  the learning curves
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace
from pathlib import Path

import numpy as np

from latr.experiments import sweep
from latr.experiments.figures import save_figure, subplots
from latr.experiments.files import check_writable_dir, write_text_atomic
from latr.experiments.pendulum_results import PendulumSettings, algo_name, load_sweep
from latr.experiments.pendulum_sweep import reproduce
from latr.experiments.sweep import moving_average
from latr.experiments.tables import markdown_row, markdown_table

SENSITIVITY_GRID: tuple[tuple[float, float], ...] = (
    (5.0, 1.0),
    (10.0, 2.0),
    (20.0, 4.0),
    (10.0, 0.5),
)
"""(N_demo_ini, r_d) pairs of the sensitivity study: the default (10, 2), half and double the
initial updates with the same 5-episode duration, and a slow decay lasting 20 episodes."""


def sensitivity(
    out: str | Path,
    grid: Sequence[tuple[float, float]] = SENSITIVITY_GRID,
    ir: float = 1.0,
    seeds: int = 2,
    episodes: int = 200,
    workers: int | None = None,
    show_progress: bool = True,
) -> Path:
    """LATR at one ir for each (N_demo_ini, r_d) of ``grid``; writes sensitivity.md/.png.

    Each grid point is a sweep directory of its own (resumable like :func:`reproduce`).

    Raises:
        ValueError: a bad setting, or ``out`` cannot be written; nothing is written then.
    """
    out = Path(out)
    sweep.check_workers(workers)
    base = replace(PendulumSettings(), include_dqn=False, irs=(ir,), seeds=seeds, episodes=episodes)
    points = [
        replace(base, latr=base.latr.with_params(n_demo_ini=n_ini, decay_ratio=r_d))
        for n_ini, r_d in grid
    ]
    check_writable_dir(out)
    results = []
    for s in points:
        n_ini, r_d = s.latr.schedule.n_demo_ini, s.latr.schedule.decay_ratio
        d = out / f"ndemo{n_ini:g}_rd{r_d:g}"
        reproduce(d, s, workers=workers, show_progress=show_progress)
        runs = load_sweep(d, s).get(algo_name(ir), [])
        results.append((n_ini, r_d, runs))
    _write_sensitivity(out, results, ir, seeds, episodes)
    return out


def _write_sensitivity(
    out: Path,
    results: list[tuple[float, float, list[dict[str, np.ndarray]]]],
    ir: float,
    seeds: int,
    episodes: int,
) -> None:
    lines = [
        f"# Sensitivity of LATR (ir = {ir}) to N_demo_ini and r_d",
        "",
        f"{seeds} seeds x {episodes} episodes per setting; mean +- sd over seeds.",
        "",
        *markdown_table(
            [
                "N_demo_ini",
                "r_d",
                "episodes with demo updates",
                "requests",
                "success (all)",
                "success (last 50)",
                "updates per frame",
            ],
            [],
        ),
    ]
    fig, ax = subplots(figsize=(8, 4.5))
    for n_ini, r_d, runs in results:
        if not runs:
            continue
        req = [np.nansum(r["requested"]) for r in runs]
        succ = [np.nanmean(r["success"]) for r in runs]
        last = [np.nanmean(r["success"][-50:]) for r in runs]
        demo_eps = [np.sum(r["n_demo"] > 0) for r in runs]
        upf = [np.sum(r["length"] * (1 + r["n_demo"])) / np.sum(r["length"]) for r in runs]
        cells = [
            f"{n_ini:g}",
            f"{r_d:g}",
            f"{np.mean(demo_eps):.1f}",
            f"{np.mean(req):.1f} +- {np.std(req):.1f}",
            f"{np.mean(succ):.3f} +- {np.std(succ):.3f}",
            f"{np.mean(last):.3f} +- {np.std(last):.3f}",
            f"{np.mean(upf):.2f}",
        ]
        lines.append(markdown_row(cells))
        n = min(len(r["reward"]) for r in runs)
        curve = np.stack([moving_average(r["reward"][:n], 10) for r in runs]).mean(axis=0)
        ax.plot(np.arange(1, n + 1), curve, lw=2, label=f"N_demo_ini={n_ini:g}, r_d={r_d:g}")
    ax.set(
        xlabel="episode",
        ylabel="reward (moving average 10, mean over seeds)",
        ylim=(-1.05, 1.05),
        title=f"LATR (ir={ir}): sensitivity to the N_demo schedule",
    )
    ax.grid(alpha=0.3)
    ax.legend(loc="upper left")
    fig.tight_layout()
    save_figure(fig, out / "sensitivity.png")
    write_text_atomic(out / "sensitivity.md", "\n".join(lines) + "\n")


__all__ = ["SENSITIVITY_GRID", "sensitivity"]
