"""LATR's parameters inside a reproduction's settings: one embedded config, a flat file.

A reproduction's settings embed one :class:`latr.core.loop.LATRConfig` (its ``latr`` field)
instead of restating k, ir, m, rule, N_demo_ini and r_d; what a run sets itself (its seed, and
for the pendulum its ir) is filled in per run. In ``settings.json`` LATR's values stay where
sweeps have always written them, side by side with the sweep's own (``"window": 5``,
``"n_demo_ini": 10.0``, ``"estimator": {...}``), so that the settings of a sweep written before
compare equal on a resume: each reproduction names the LATR keys its files have always held
(:func:`latr_entries`), and a LATR value not among them is written only where it differs from
its default.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from dataclasses import asdict, fields, is_dataclass
from typing import Any

from latr.core.estimator import EstimatorConfig
from latr.core.loop import LATRConfig
from latr.core.schedule import DemoSchedule
from latr.core.trigger import TeachingTrigger

LATR_TYPES: dict[str, str] = {
    **{f.name: str(f.type) for f in fields(TeachingTrigger)},
    **{f.name: str(f.type) for f in fields(DemoSchedule)},
    **{f.name: str(f.type) for f in fields(LATRConfig) if f.name not in ("trigger", "schedule")},
}
"""Every key of :meth:`LATRConfig.to_dict` and the type its value has (annotation text)."""


def latr_entries(
    latr: LATRConfig, written: Iterable[str], per_run: Iterable[str] = ()
) -> dict[str, Any]:
    """LATR's entries of a ``settings.json``.

    Args:
        latr: the embedded config.
        written: the keys the reproduction's files have always held, always written.
        per_run: keys each run sets itself (its seed, ...), never written.

    Returns:
        The ``written`` keys of ``latr.to_dict()``, then any other key whose value differs
        from ``LATRConfig()``'s.
    """
    mine, default = latr.to_dict(), LATRConfig().to_dict()
    keep, skip = list(written), set(per_run)
    out = {k: mine[k] for k in keep}
    out.update(
        {k: v for k, v in mine.items() if k not in out and k not in skip and v != default[k]}
    )
    return out


def settings_dict(settings: Any, written: Iterable[str], per_run: Iterable[str]) -> dict[str, Any]:
    """A reproduction's settings as ``settings.json`` holds them, field by field.

    Its ``latr`` field becomes :func:`latr_entries` (``written``, ``per_run``) in its place; a
    dataclass field becomes its dict; any other value is written as it is.
    """
    d: dict[str, Any] = {}
    for f in fields(settings):
        value = getattr(settings, f.name)
        if f.name == "latr":
            d.update(latr_entries(value, written, per_run))
        else:
            d[f.name] = asdict(value) if is_dataclass(value) else value  # type: ignore[arg-type]
    return d


def read_latr_entries(
    d: dict[str, Any],
    written: Iterable[str],
    per_run: Iterable[str],
    typed: Callable[[Any, str, str], Any],
    read_estimator: Callable[[Any], EstimatorConfig],
) -> tuple[LATRConfig, list[str]]:
    """The embedded config from a settings dict, and the ``written`` keys it lacks.

    LATR's keys are taken out of ``d``; each value is checked by ``typed(value, annotation,
    key)`` (which raises ``ValueError`` naming the key), ``estimator`` read by
    ``read_estimator``. A key of ``per_run`` is left in ``d`` (an unknown key there).

    Raises:
        ValueError: a value of the wrong type, or one LATR refuses.
    """
    skip = set(per_run)
    given = {k: d.pop(k) for k in list(d) if k in LATR_TYPES and k not in skip}
    missing = [k for k in written if k not in given]
    values: dict[str, Any] = {}
    for key, value in given.items():
        values[key] = (
            read_estimator(value) if key == "estimator" else typed(value, LATR_TYPES[key], key)
        )
    if missing:
        return LATRConfig(), missing
    return LATRConfig().with_params(**values), []


__all__ = ["LATR_TYPES", "latr_entries", "read_latr_entries", "settings_dict"]
