"""The experiments' tables: CSV files of dict rows and Markdown tables.

Every ``*.csv`` a command writes is :func:`csv_text` of its rows (one column per key, missing
cells empty), written atomically (:func:`write_rows_csv`, through
:func:`latr.experiments.files.write_text_atomic`); every Markdown table is
:func:`markdown_table` of its header and cells.
"""

from __future__ import annotations

import csv
import io
import math
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from latr.experiments.files import write_text_atomic

ALIGN = {"l": "---", "r": "---:"}
"""Markdown's column separators by alignment letter (left is Markdown's default)."""


def csv_text(rows: Iterable[dict[str, Any]], fieldnames: Sequence[str]) -> str:
    """CSV text of ``rows`` with the given columns (missing cells empty), header first."""
    buf = io.StringIO()
    writer = csv.DictWriter(buf, fieldnames=list(fieldnames), restval="")
    writer.writeheader()
    writer.writerows(rows)
    return buf.getvalue()


def write_rows_csv(path: Path, rows: list[dict[str, Any]]) -> None:
    """Write dict rows (keys of the first row as header) to a CSV file atomically."""
    write_text_atomic(path, csv_text(rows, list(rows[0])))


def markdown_row(cells: Iterable[object]) -> str:
    """One line of a Markdown table: ``| a | b |`` (each cell as ``str``)."""
    return "| " + " | ".join(str(c) for c in cells) + " |"


def markdown_table(
    header: Sequence[object], rows: Iterable[Iterable[object]], align: str = ""
) -> list[str]:
    """The lines of a Markdown table: the header, the separator, one line per row.

    Args:
        header: the column titles.
        rows: the cells of each row (each written as ``str``).
        align: one letter per column, ``l`` (left, ``---``) or ``r`` (right, ``---:``); the
            default leaves every column left-aligned.

    Raises:
        ValueError: ``align`` is not one valid letter per column.
    """
    align = align or "l" * len(header)
    if len(align) != len(header) or any(a not in ALIGN for a in align):
        raise ValueError(
            f"align must be one of {sorted(ALIGN)} per column ({len(header)}), got {align!r}"
        )
    separator = "|" + "".join(ALIGN[a] + "|" for a in align)
    return [markdown_row(header), separator, *(markdown_row(r) for r in rows)]


def mean_sd_rows(
    rows: Sequence[dict[str, Any]], keys: Sequence[str], group: str = "algorithm"
) -> list[list[Any]]:
    """One table row per value of ``group``, in order of first appearance.

    The row is the value, its count of rows and ``"mean +- sd"`` of each of ``keys`` over them
    (empty cells left out; ``-`` where none is left).
    """
    out = []
    for name in dict.fromkeys(r[group] for r in rows):
        mine = [r for r in rows if r[group] == name]
        cells = []
        for key in keys:
            x = np.array([float(r[key]) if r[key] != "" else math.nan for r in mine])
            x = x[~np.isnan(x)]
            cells.append(f"{x.mean():.3g} +- {x.std():.2g}" if len(x) else "-")
        out.append([name, len(mine), *cells])
    return out


__all__ = ["csv_text", "markdown_row", "markdown_table", "mean_sd_rows", "write_rows_csv"]
