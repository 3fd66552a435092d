"""The cost of teaching: the teacher's time per run and per skill (``latr report teaching``).

Teaching costs a person time, the paper's stated future work. Every LATR run writes
``teachings.csv`` (:data:`latr.experiments.runner.TEACHINGS_CSV`): one row per request with its
outcome, the transitions stored and the wall time the teacher took. :func:`teaching_rows` reads
the runs below the given directories (a run, or a sweep holding many) and
:func:`teaching_report` sums them per run and per skill (the run's environment id). A simulated
teacher's seconds are the time the simulation of its teaching took, not a person's.
"""

from __future__ import annotations

import csv
import json
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from latr.experiments.files import read_json_object
from latr.experiments.runner import TEACHING_COLUMNS, TEACHINGS_CSV
from latr.experiments.tables import markdown_table


class TeachingLogError(ValueError):
    """A missing or malformed teaching log; the message names the file."""


def _runs(paths: Sequence[str | Path]) -> list[Path]:
    found: list[Path] = []
    for p in map(Path, paths):
        if not p.is_dir():
            raise TeachingLogError(f"{p} is not a directory; give a run or a sweep directory")
        if (p / TEACHINGS_CSV).is_file():
            found.append(p)
        else:
            found += sorted(f.parent for f in p.rglob(TEACHINGS_CSV))
    if not found:
        raise TeachingLogError(
            f"no {TEACHINGS_CSV} under {', '.join(map(str, paths))}: only LATR runs written by "
            "this version log their teachings"
        )
    return found


def _float(text: str, file: Path, line: int) -> float:
    if text == "":
        return math.nan
    try:
        return float(text)
    except ValueError as err:
        raise TeachingLogError(f"{file}, line {line}: not a number: {text!r}") from err


def teaching_rows(paths: Sequence[str | Path]) -> list[dict[str, Any]]:
    """One row per run found below ``paths``: requests, outcomes, frames and the teacher's time.

    Raises:
        TeachingLogError: a path that is no directory, no log below the paths, or a malformed
            log (naming the file and line).
    """
    rows = []
    for run in _runs(paths):
        file = run / TEACHINGS_CSV
        with file.open(newline="") as f:
            reader = csv.DictReader(f)
            if reader.fieldnames is None or list(reader.fieldnames) != list(TEACHING_COLUMNS):
                raise TeachingLogError(
                    f"{file}: header {reader.fieldnames}, expected {','.join(TEACHING_COLUMNS)}"
                )
            events = list(reader)
        seconds = [_float(e["seconds"], file, i + 2) for i, e in enumerate(events)]
        frames = [_float(e["transitions"], file, i + 2) for i, e in enumerate(events)]
        stored = sum(e["outcome"] == "stored" for e in events)
        env_id = ""
        if (run / "summary.json").is_file():
            try:
                env_id = str(read_json_object(run / "summary.json").get("env_id", ""))
            except (ValueError, json.JSONDecodeError):
                env_id = ""
        known = [s for s in seconds if not math.isnan(s)]
        rows.append(
            {
                "run": str(run),
                "skill": env_id or "?",
                "requests": len(events),
                "stored": stored,
                "failed": len(events) - stored,
                "frames_taught": int(sum(f for f in frames if not math.isnan(f))),
                "teacher_seconds": round(sum(known), 3),
                "seconds_per_teaching": round(sum(known) / len(known), 3) if known else math.nan,
                "timed": len(known),
            }
        )
    return rows


def teaching_report(rows: Sequence[dict[str, Any]]) -> str:
    """Markdown tables of :func:`teaching_rows`: per run, then per skill."""
    head = ["requests", "stored", "failed", "frames taught", "teacher's time [s]", "s / teaching"]
    per_run = [
        [
            r["run"],
            r["requests"],
            r["stored"],
            r["failed"],
            r["frames_taught"],
            f"{r['teacher_seconds']:.1f}",
            _num(r["seconds_per_teaching"]),
        ]
        for r in rows
    ]
    per_skill = []
    for skill in dict.fromkeys(r["skill"] for r in rows):
        mine = [r for r in rows if r["skill"] == skill]
        secs = sum(r["teacher_seconds"] for r in mine)
        timed = sum(r["timed"] for r in mine)
        per_skill.append(
            [
                skill,
                sum(r["requests"] for r in mine),
                sum(r["stored"] for r in mine),
                sum(r["failed"] for r in mine),
                sum(r["frames_taught"] for r in mine),
                f"{secs:.1f}",
                _num(secs / timed if timed else math.nan),
                len(mine),
            ]
        )
    lines = [
        "## Teaching per run",
        "",
        *markdown_table(["run", *head], per_run, align="l" + "r" * len(head)),
        "",
        "## Teaching per skill",
        "",
        *markdown_table(["skill", *head, "runs"], per_skill, align="l" + "r" * (len(head) + 1)),
    ]
    return "\n".join(lines) + "\n"


def _num(x: float) -> str:
    return "—" if math.isnan(x) else f"{x:.2f}"


__all__ = ["TeachingLogError", "teaching_report", "teaching_rows"]
