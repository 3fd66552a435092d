"""Figures of the experiments: matplotlib on its file-only backend, saved atomically.

Every figure is drawn through :func:`pyplot` or :func:`subplots`, which select matplotlib's
Agg backend (files only, no display needed) before pyplot is first imported, and written
through :func:`save_figure` (:func:`latr.core.atomic.atomic_write`: an interrupted command
leaves the old figure or none). matplotlib is imported on first use only, so the worker
processes of a sweep never load it.
"""

from __future__ import annotations

import functools
from pathlib import Path
from types import ModuleType
from typing import Any

from latr.core.atomic import atomic_write
from latr.experiments.files import check_writable_file


@functools.cache
def pyplot() -> ModuleType:
    """``matplotlib.pyplot`` on the Agg backend (selected here, once)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def subplots(*args: Any, **kwargs: Any) -> tuple[Any, Any]:
    """``(figure, axes)`` of ``matplotlib.pyplot.subplots`` on the Agg backend."""
    fig, axes = pyplot().subplots(*args, **kwargs)
    return fig, axes


def check_figure_path(path: str | Path, what: str = "figure") -> None:
    """Raise ``ValueError`` unless matplotlib can write ``path`` (by its suffix) there."""
    from matplotlib.backend_bases import FigureCanvasBase

    path = Path(path)
    check_writable_file(path, what)
    formats = sorted(FigureCanvasBase.get_supported_filetypes())
    if path.suffix.lstrip(".").lower() not in formats:
        raise ValueError(
            f"{what} {path}: unknown figure format {path.suffix or '(no suffix)'!r}; "
            f"valid suffixes: {', '.join('.' + f for f in formats)}"
        )


def save_figure(fig: Any, path: Path, dpi: int = 120) -> None:
    """Save a matplotlib figure atomically (:func:`latr.core.atomic.atomic_write`), close it.

    The format is the suffix of ``path`` (``.png``, ``.pdf``, ...).
    """
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        with atomic_write(path) as f:
            fig.savefig(f, dpi=dpi, format=path.suffix.lstrip(".") or None)
    finally:
        pyplot().close(fig)


__all__ = ["check_figure_path", "pyplot", "save_figure", "subplots"]
