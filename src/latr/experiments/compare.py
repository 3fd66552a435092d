"""Finished pendulum sweeps side by side: training success per window of episodes.

Each sweep directory (written by ``latr reproduce pendulum``) may hold other settings, e.g. a
different discount or target-copy interval. The comparison reads the finished runs of each,
optionally only some seeds and only the first ``episodes`` episodes (nothing in a run depends
on its total length, so the first 300 episodes of a 750-episode run are a 300-episode run),
and writes::

    OUT/compare.md, OUT/compare.csv     success per window, requests, per (sweep, algorithm)
    OUT/compare.png                     the moving-average reward curves
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from latr.experiments.figures import save_figure, subplots
from latr.experiments.files import check_writable_dir, write_text_atomic
from latr.experiments.pendulum_results import load_settings
from latr.experiments.runner import read_episodes
from latr.experiments.sweep import plot_reward_band
from latr.experiments.tables import markdown_table, write_rows_csv

Runs = dict[str, list[dict[str, np.ndarray]]]


def load_runs(
    sweep: Path,
    seeds: Sequence[int] | None = None,
    episodes: int | None = None,
    algorithms: Sequence[str] | None = None,
) -> Runs:
    """Per algorithm, the episode columns of the finished runs of one sweep.

    Args:
        sweep: a sweep directory.
        seeds: keep only these seeds (default: all).
        episodes: keep only the first ``episodes`` episodes of each run.
        algorithms: keep only these algorithms (``dqn``, ``latr_ir10.0``, ...; default: all).

    Raises:
        FileNotFoundError: not a sweep directory, or a finished run without ``episodes.csv``.
        ValueError: a corrupt ``settings.json`` or ``episodes.csv`` (named), or a run shorter
            than ``episodes``.
    """
    load_settings(sweep)  # a sweep directory, with valid settings
    res: Runs = {}
    for summary in sorted(sweep.glob("runs/*/seed*/summary.json")):
        run = summary.parent
        if seeds is not None and int(run.name.removeprefix("seed")) not in seeds:
            continue
        if algorithms is not None and run.parent.name not in algorithms:
            continue
        ep = read_episodes(run)
        if episodes is not None:
            if len(ep["episode"]) < episodes:
                raise ValueError(f"{run} has {len(ep['episode'])} episodes, fewer than {episodes}")
            ep = {k: v[:episodes] for k, v in ep.items()}
        res.setdefault(run.parent.name, []).append(ep)
    return res


def _windows(n: int, window: int) -> list[tuple[int, int]]:
    return [(a, min(a + window, n)) for a in range(0, n, window)]


def compare_rows(sweeps: dict[str, Runs], window: int) -> list[dict[str, Any]]:
    """One row per (sweep, algorithm): success per window (mean +- sd over runs), requests."""
    rows = []
    for label, runs in sweeps.items():
        for algo, eps in runs.items():
            n = min(len(r["success"]) for r in eps)
            row: dict[str, Any] = {"sweep": label, "algorithm": algo, "runs": len(eps)}
            for a, b in _windows(n, window):
                vals = [float(np.mean(r["success"][a:b])) for r in eps]
                row[f"success_{a + 1}-{b}"] = f"{np.mean(vals):.3f} +- {np.std(vals):.3f}"
            row["success_all"] = round(float(np.mean([np.mean(r["success"][:n]) for r in eps])), 3)
            req = [np.nansum(r["requested"][:n]) if "requested" in r else 0.0 for r in eps]
            row["requests"] = round(float(np.mean(req)), 1)
            rows.append(row)
    cols = list(dict.fromkeys(k for r in rows for k in r))  # sweeps may differ in length
    return [{c: r.get(c, "") for c in cols} for r in rows]


def compare_markdown(rows: list[dict[str, Any]], command: str = "") -> str:
    """The rows as a Markdown table (one column per window)."""
    cols = list(rows[0]) if rows else []
    lines = ["# Training success of pendulum sweeps, side by side", ""]
    if command:
        lines += [f"`{command}`", ""]
    lines += [
        "Success rate (episode stood >= 195 frames) per window of episodes, mean +- sd over "
        "runs; requests: mean teaching requests in those episodes.",
        "",
        *markdown_table(cols, ([r.get(c, "") for c in cols] for r in rows)),
    ]
    return "\n".join(lines) + "\n"


def plot_compare(sweeps: dict[str, Runs], path: Path, smooth: int = 50) -> None:
    """Mean +- 1 sigma of the moving-average reward of every (sweep, algorithm)."""
    fig, ax = subplots(figsize=(9, 4.5))
    for label, runs in sweeps.items():
        for algo, eps in runs.items():
            name = f"{label}: {algo} ({len(eps)} runs)"
            plot_reward_band(ax, eps, smooth, name, lw=1.8, alpha=0.12)
    ax.set(
        xlabel="episode",
        ylabel=f"reward (moving average over {smooth} episodes)",
        ylim=(-1.05, 1.05),
        title="Pendulum sweeps compared (mean ± 1σ over runs)",
    )
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="upper left")
    fig.tight_layout()
    save_figure(fig, path)


def compare(
    sweeps: Sequence[Path],
    out: Path,
    labels: Sequence[str] | None = None,
    seeds: Sequence[int] | None = None,
    episodes: int | None = None,
    window: int = 150,
    command: str = "",
    algorithms: Sequence[str] | None = None,
) -> list[dict[str, Any]]:
    """Compare sweeps; write ``compare.md``, ``compare.csv`` and ``compare.png`` into ``out``.

    Raises:
        FileNotFoundError: a path that is not a sweep directory.
        ValueError: bad options, corrupt sweep files, or an ``out`` that cannot be written;
            nothing is written then.
    """
    check_writable_dir(out)
    if labels and len(labels) != len(sweeps):
        raise ValueError(f"{len(labels)} labels for {len(sweeps)} sweeps")
    if window < 1:
        raise ValueError(f"window must be >= 1, got {window}")
    names = list(labels) if labels else [p.name for p in sweeps]
    if len(set(names)) != len(names):
        raise ValueError(f"sweep labels must differ, got {names}; give --label")
    loaded = {
        name: load_runs(p, seeds, episodes, algorithms)
        for name, p in zip(names, sweeps, strict=True)
    }
    rows = compare_rows(loaded, window)
    if not rows:
        raise ValueError("no finished runs in these sweeps (for these seeds and algorithms)")
    out.mkdir(parents=True, exist_ok=True)
    write_rows_csv(out / "compare.csv", rows)
    write_text_atomic(out / "compare.md", compare_markdown(rows, command))
    write_text_atomic(
        out / "compare.json",
        json.dumps({"sweeps": dict(zip(names, map(str, sweeps), strict=True))}, indent=2),
    )
    plot_compare(loaded, out / "compare.png")
    return rows
