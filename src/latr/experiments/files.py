"""Where the commands read and write: output checks, atomic writes, JSON files named in errors.

Every command checks where it will write before doing any work (:func:`check_writable_dir`,
:func:`check_writable_file`), so a bad ``--out`` costs nothing and creates nothing. Results are
written to a temporary file in the target folder, flushed to disk and renamed into place
(:func:`atomic_write`): an interrupted command leaves the old file or none, never half of one.
"""

from __future__ import annotations

import json
import os
import shutil
import tempfile
from pathlib import Path
from typing import Any

from latr.core.atomic import atomic_write

RUN_ENTRIES = (
    "episodes.csv",
    "teachings.csv",
    "summary.json",
    "agent",
    "tb",
    "run.png",
    "evaluation.csv",
    "evaluation.md",
)
"""What a run directory holds (``latr train``, then ``latr plot`` and ``latr evaluate``)."""


class OutputError(ValueError):
    """An output path that cannot be written, or that holds results not to be mixed with."""


def _first_existing(path: Path) -> Path:
    """``path`` or its nearest ancestor that exists (the current directory at worst)."""
    for p in (path, *path.parents):
        if os.path.lexists(p):
            return p
    return Path.cwd()


def _probe(folder: Path) -> str | None:
    """Why nothing can be created in ``folder`` (None if something can); leaves nothing behind.

    ``os.access`` is not enough: it says yes to root on a read-only or special file system.
    """
    try:
        os.rmdir(tempfile.mkdtemp(dir=folder, prefix=".latr-probe-"))
    except OSError as err:
        return err.strerror or str(err)
    return None


def check_writable_dir(path: str | Path, what: str = "output directory") -> None:
    """Raise :class:`OutputError` unless ``path`` is, or can be made, a writable directory.

    Creates nothing. ``path`` may exist (a directory in which files can be created) or not (its
    nearest existing ancestor must be a directory in which one can be created).

    Args:
        path: the directory a command will write into.
        what: how the error names it (``--out``, ``run directory``, ...).
    """
    path = Path(path)
    if path.is_symlink() and not path.exists():
        raise OutputError(f"{what} {path} is a broken symbolic link")
    if path.exists():
        if not path.is_dir():
            raise OutputError(f"{what} {path} is an existing file, not a directory")
        reason = _probe(path)
        if reason is not None:
            raise OutputError(f"{what} {path} is not writable ({reason})")
        return
    base = _first_existing(path)
    if not base.is_dir():
        raise OutputError(f"{what} {path} lies below the file {base}, so it cannot be created")
    reason = _probe(base)
    if reason is not None:
        raise OutputError(f"{what} {path} cannot be created: {base} is not writable ({reason})")


def check_writable_file(path: str | Path, what: str = "output file") -> None:
    """Raise :class:`OutputError` unless a file can be written at ``path``; creates nothing."""
    path = Path(path)
    if path.is_dir():
        raise OutputError(f"{what} {path} is a directory; give a file name")
    check_writable_dir(path.parent, f"{what} {path}: folder")


def run_entries(path: str | Path) -> list[str]:
    """The entries of :data:`RUN_ENTRIES` that exist in ``path``."""
    path = Path(path)
    return [name for name in RUN_ENTRIES if os.path.lexists(path / name)]


def check_run_dir(
    path: str | Path,
    overwrite: bool = False,
    what: str = "--out",
    hint: str = "give --overwrite to replace it, or choose another directory",
) -> None:
    """Check that a run can be written into ``path``; creates and removes nothing.

    Args:
        path: the run directory.
        overwrite: accept a directory that holds a run (to be cleared by :func:`clear_run_dir`).
        what: how the error names ``path``.
        hint: what the error tells to do about an existing run.

    Raises:
        OutputError: ``path`` cannot be a writable directory, or it already holds a run and
            ``overwrite`` is not set (a new run would mix its TensorBoard logs and figures
            with the old one's).
    """
    check_writable_dir(path, what)
    found = run_entries(path)
    if found and not overwrite:
        raise OutputError(f"{what} {path} already holds a run ({', '.join(found)}); {hint}")


def clear_run_dir(path: str | Path) -> None:
    """Remove a run's entries (:data:`RUN_ENTRIES`, and temporary files a killed run left).

    Other files in ``path`` are kept.
    """
    path = Path(path)
    if not path.is_dir():
        return
    for entry in path.iterdir():
        name = entry.name
        if name in RUN_ENTRIES or any(name.startswith(f".{e}.") for e in RUN_ENTRIES):
            if entry.is_dir() and not entry.is_symlink():
                shutil.rmtree(entry)
            else:
                entry.unlink()


def write_text_atomic(path: Path, text: str) -> None:
    """Write ``text`` (UTF-8) to ``path`` through :func:`atomic_write`."""
    with atomic_write(path) as f:
        f.write(text.encode("utf-8"))


def read_json(path: str | Path) -> Any:
    """The content of a JSON file; every error names the file.

    Raises:
        FileNotFoundError: no such file.
        ValueError: the file cannot be read or is not JSON.
    """
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"no file {path}")
    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except UnicodeDecodeError as err:
        raise ValueError(f"{path} is not a text file ({err.reason})") from err
    except json.JSONDecodeError as err:
        raise ValueError(f"{path} is not valid JSON ({err})") from err
    except OSError as err:
        raise ValueError(f"{path} cannot be read ({err.strerror or err})") from err


def read_json_object(path: str | Path) -> dict[str, Any]:
    """Like :func:`read_json`, for a file that must hold a JSON object."""
    data = read_json(path)
    if not isinstance(data, dict):
        raise ValueError(f"{path} must hold a JSON object, not a {type(data).__name__}")
    return data
