"""The inverted-pendulum experiment's settings and results (paper IV-A: Fig. 3 and Table I).

:class:`PendulumSettings` is the sweep: DQN and LATR with ir in {0.5, 1.0, 10.0}, 10 seeds x 750
episodes each, on ``latr/SparseCartPole-v0``. A sweep directory holds its settings, written by
:mod:`latr.experiments.pendulum_sweep` and read back by :func:`load_settings`, and the results
drawn from its finished runs (:func:`write_results`)::

    DIR/settings.json                    the settings of the sweep
    DIR/fig3.png                         mean +- 1 sigma learning curves (Fig. 3)
    DIR/table1.csv, DIR/table1.md        average teaching requests beside the paper's (Table I)
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields, replace
from pathlib import Path
from typing import Any

import numpy as np

from latr.core.estimator import EstimatorConfig
from latr.experiments import sweep
from latr.experiments.figures import save_figure, subplots
from latr.experiments.files import read_json_object, write_text_atomic
from latr.experiments.latr_settings import read_latr_entries, settings_dict
from latr.experiments.runner import DQNSettings
from latr.experiments.sweep import plot_reward_band
from latr.experiments.tables import markdown_table, write_rows_csv
from latr.learners.sb3 import LATRConfig

ENV_ID = "latr/SparseCartPole-v0"
PAPER_REQUESTS = {"dqn": 0.0, "latr_ir0.5": 1.6, "latr_ir1.0": 59.3, "latr_ir10.0": 148.0}
"""Table I of the paper: average number of teaching requests over 10 sets of 750 episodes."""
PAPER_EPISODES = 750
"""Episodes per run behind the paper's Table I."""


@dataclass(frozen=True)
class PendulumSettings:
    """The sweep of paper IV-A.

    Attributes:
        episodes: episodes per run (paper: 750).
        seeds: runs per algorithm (paper: 10 sets).
        irs: LATR's improve thresholds (paper: 0.5, 1.0, 10.0).
        include_dqn: also run the plain DQN baseline.
        latr: LATR's parameters of every LATR run, the defaults of :class:`LATRConfig`: k = m = 5
            and Algorithm 2's rule (paper IV-A; ``"paper"`` reproduces Table I), N_demo_ini = 10
            and r_d = 2 (not in the paper; see docs/results/pendulum/sensitivity.md), the
            estimator of paper IV-A (100 ReLU, Adam 1e-3), demonstration updates also during
            SB3's warm-up (settings written before that option existed read as False, the
            behaviour that produced them). Each run sets its own ir (from ``irs``) and seed
            (LATR's and the estimator's): ``latr``'s are not used.
        dqn: the shared Q-learning settings (paper: 150-150 tanh, gamma 0.95, eps 0.2, Adam 1e-3).
        first_seed: seed of the first run; run i uses first_seed + i.
    """

    episodes: int = 750
    seeds: int = 10
    irs: tuple[float, ...] = (0.5, 1.0, 10.0)
    include_dqn: bool = True
    latr: LATRConfig = field(default_factory=LATRConfig)
    dqn: DQNSettings = field(default_factory=DQNSettings)
    first_seed: int = 0

    def __post_init__(self) -> None:
        for name in ("episodes", "seeds"):
            if getattr(self, name) < 1:
                raise ValueError(f"{name} must be >= 1, got {getattr(self, name)}")
        if self.first_seed < 0:
            raise ValueError(f"first_seed must be >= 0, got {self.first_seed}")
        if any(not ir >= 0 for ir in self.irs):  # also refuses NaN
            raise ValueError(f"ir must be a number >= 0 (or inf), got {list(self.irs)}")
        if not self.irs and not self.include_dqn:
            raise ValueError("nothing to run: no ir given and the DQN baseline left out")
        if not isinstance(self.latr, LATRConfig):
            raise ValueError(f"latr must be a LATRConfig, got {self.latr!r}")
        for ir in self.irs:
            self.latr_config(ir, self.first_seed)

    @classmethod
    def quick(cls) -> PendulumSettings:
        """A small version for CI and the demo: 2 seeds x 40 episodes, updates from frame 200."""
        return cls(episodes=40, seeds=2, dqn=replace(DQNSettings(), learning_starts=200))

    def latr_config(self, ir: float, seed: int) -> LATRConfig:
        """LATR's parameters for one run: ``latr`` with the run's ir and seed."""
        estimator = replace(self.latr.estimator, seed=seed)
        return self.latr.with_params(improve_threshold=ir, seed=seed, estimator=estimator)

    def runs(self) -> list[RunKey]:
        """All runs, seed-major so that partial results cover every algorithm."""
        algos = (["dqn"] if self.include_dqn else []) + [algo_name(ir) for ir in self.irs]
        return [RunKey(a, self.first_seed + i) for i in range(self.seeds) for a in algos]

    def to_dict(self) -> dict[str, Any]:
        """JSON-able form, LATR's values beside the sweep's (see ``latr_settings``)."""
        return settings_dict(self, LATR_KEYS, LATR_PER_RUN)


LATR_KEYS = (
    *("window", "interval", "rule", "n_demo_ini", "decay_ratio"),
    *("demo_updates_in_warmup", "estimator"),
)
"""LATR's keys every pendulum ``settings.json`` holds (:func:`latr_entries`)."""
LATR_PER_RUN = ("improve_threshold", "seed")
"""LATR's values each run sets itself (``irs``; the run's seed)."""


def settings_from_dict(d: dict[str, Any]) -> PendulumSettings:
    """Inverse of :meth:`PendulumSettings.to_dict` (reads ``settings.json``).

    Raises:
        ValueError: a missing or unknown key, a value of the wrong type or out of range.
    """
    d = dict(d)
    d.pop("teacher_sha256", None)
    d.pop("warmup_actions", None)
    d.pop("backend", None)  # who trained the runs (a fast sweep's "fast"), not a setting
    # written before the option existed: demonstration updates waited for learning_starts
    d.setdefault("demo_updates_in_warmup", False)
    latr, missing = read_latr_entries(
        d,
        LATR_KEYS,
        LATR_PER_RUN,
        _typed,
        lambda e: EstimatorConfig(**_fields_of(EstimatorConfig, e, "estimator.")),
    )
    values = _fields_of(PendulumSettings, d, "", embedded=("latr",), missing=missing)
    values["dqn"] = DQNSettings(**_fields_of(DQNSettings, d["dqn"], "dqn."))
    return PendulumSettings(latr=latr, **values)


def _fields_of(
    cls: type[Any],
    d: Any,
    prefix: str,
    embedded: tuple[str, ...] = (),
    missing: list[str] | None = None,
) -> dict[str, Any]:
    """The keyword arguments of dataclass ``cls`` in ``d``, each checked against its type.

    ``embedded``: fields read apart (not keys of ``d``); ``missing``: keys already found
    missing, reported with this class's own.
    """
    if not isinstance(d, dict):
        raise ValueError(f"{prefix.rstrip('.') or 'the settings'} must be an object, got {d!r}")
    names = {f.name: f for f in fields(cls) if f.name not in embedded}
    missing = [*[n for n in names if n not in d], *(missing or [])]
    unknown = [k for k in d if k not in names]
    problems = []
    if missing:
        problems.append("missing key(s) " + ", ".join(prefix + n for n in missing))
    if unknown:
        problems.append("unknown key(s) " + ", ".join(prefix + k for k in unknown))
    if problems:
        raise ValueError("; ".join(problems))
    out: dict[str, Any] = {}
    for name, f in names.items():
        out[name] = _typed(d[name], str(f.type), prefix + name)
    return out


def _typed(value: Any, annotation: str, key: str) -> Any:
    """``value`` as the type named by ``annotation``; nested settings are left as they are."""
    if annotation.endswith(" | None"):
        return None if value is None else _typed(value, annotation.removesuffix(" | None"), key)

    def number(x: Any) -> bool:
        return isinstance(x, int | float) and not isinstance(x, bool)

    def integer(x: Any) -> bool:
        return isinstance(x, int) and not isinstance(x, bool)

    checks: dict[str, tuple[Any, str]] = {
        "int": (integer, "an integer"),
        "float": (number, "a number"),
        "bool": (lambda x: isinstance(x, bool), "true or false"),
        "str": (lambda x: isinstance(x, str), "a string"),
        "Rule": (lambda x: isinstance(x, str), "a string"),
        "Features": (lambda x: isinstance(x, str), "a string"),
    }
    if annotation in checks:
        ok, what = checks[annotation]
        if not ok(value):
            raise ValueError(f"{key!r} must be {what}, got {value!r}")
        return float(value) if annotation == "float" else value
    if annotation in ("tuple[float, ...]", "tuple[int, ...]"):
        ok = number if "float" in annotation else integer
        if not isinstance(value, list) or not all(ok(x) for x in value):
            kind = "numbers" if "float" in annotation else "integers"
            raise ValueError(f"{key!r} must be a list of {kind}, got {value!r}")
        return tuple(float(x) for x in value) if "float" in annotation else tuple(value)
    if annotation in ("DQNSettings", "EstimatorConfig"):
        return value  # read by their own _fields_of
    raise TypeError(f"no reader for a setting of type {annotation}")  # pragma: no cover


def load_settings(path: str | Path) -> PendulumSettings:
    """The settings of a sweep from its ``settings.json``; every error names the file.

    Raises:
        FileNotFoundError: no such file (not a sweep directory).
        ValueError: the file is not valid JSON or not a sweep's settings.
    """
    path = Path(path)
    if path.is_dir():
        path = path / "settings.json"
    if not path.is_file():
        raise FileNotFoundError(f"{path.parent} is not a sweep directory (no settings.json)")
    d = read_json_object(path)
    try:
        return settings_from_dict(d)
    except ValueError as err:
        raise ValueError(f"{path} is not a sweep's settings: {err}") from err


def algo_name(ir: float | None) -> str:
    """Directory and table name of an algorithm: ``dqn`` or ``latr_ir<ir>``."""
    return "dqn" if ir is None else f"latr_ir{float(ir)}"


class RunKey(sweep.RunKey):
    """One run of the sweep (``algo`` is ``dqn`` or ``latr_ir<ir>``)."""

    @property
    def ir(self) -> float | None:
        """LATR's ir, None for DQN."""
        return None if self.algo == "dqn" else float(self.algo.removeprefix("latr_ir"))


# ---- results -----------------------------------------------------------------------------
def load_sweep(out: Path, settings: PendulumSettings) -> dict[str, list[dict[str, np.ndarray]]]:
    """Per algorithm, the episode columns of each finished run."""
    found = sweep.finished_runs(settings.runs(), out)
    return {algo: [cols for _, cols in runs] for algo, runs in found.items()}


def write_results(out: Path, settings: PendulumSettings) -> int:
    """Write ``fig3.png``, ``table1.csv`` and ``table1.md`` from the finished runs in ``out``.

    Returns:
        The number of finished runs (nothing is written when there is none).
    """
    sweep = load_sweep(out, settings)
    if not sweep:
        return 0
    rows = table1_rows(sweep, settings)
    write_rows_csv(out / "table1.csv", rows)
    write_text_atomic(out / "table1.md", table1_markdown(rows, settings))
    plot_fig3(sweep, settings, out / "fig3.png")
    return sum(len(runs) for runs in sweep.values())


def table1_rows(
    sweep: dict[str, list[dict[str, np.ndarray]]], settings: PendulumSettings
) -> list[dict[str, Any]]:
    """One row per algorithm: requests (mean, sigma) beside the paper's, and success rates."""
    rows = []
    for algo in dict.fromkeys(k.algo for k in settings.runs()):
        runs = sweep.get(algo, [])
        req = [np.nansum(r["requested"]) if "requested" in r else 0.0 for r in runs]
        succ = [np.nanmean(r["success"]) for r in runs]
        last = [np.nanmean(r["success"][-100:]) for r in runs]
        rows.append(
            {
                "algorithm": algo,
                "runs": len(runs),
                "requests_mean": _r(np.mean(req)) if runs else "",
                "requests_std": _r(np.std(req)) if runs else "",
                # the paper's counts are totals over 750 episodes: not comparable otherwise
                "paper_requests": PAPER_REQUESTS.get(algo, "")
                if settings.episodes == PAPER_EPISODES
                else "",
                "success_rate": _r(np.mean(succ)) if runs else "",
                "success_last100": _r(np.mean(last)) if runs else "",
            }
        )
    return rows


def _r(x: float) -> float:
    return round(float(x), 3)


def table1_markdown(rows: list[dict[str, Any]], settings: PendulumSettings) -> str:
    """Table I as Markdown, measured beside the paper's."""
    lines = [
        "# Table I: average number of teaching requests",
        "",
        f"{settings.seeds} seeds x {settings.episodes} episodes planned per algorithm; "
        "`runs` is how many have finished."
        + (
            ""
            if settings.episodes == PAPER_EPISODES
            else f" The paper's counts are over {PAPER_EPISODES} episodes and are not shown."
        ),
        "",
        *markdown_table(
            [
                "algorithm",
                "runs",
                "requests (measured, mean +- sd)",
                "requests (paper)",
                "success rate (all episodes)",
                "success rate (last 100)",
            ],
            (
                [
                    r["algorithm"],
                    r["runs"],
                    f"{r['requests_mean']} +- {r['requests_std']}" if r["runs"] else "-",
                    r["paper_requests"],
                    r["success_rate"],
                    r["success_last100"],
                ]
                for r in rows
            ),
        ),
    ]
    return "\n".join(lines) + "\n"


def plot_fig3(
    sweep: dict[str, list[dict[str, np.ndarray]]],
    settings: PendulumSettings,
    path: Path,
    smooth: int = 50,
) -> None:
    """Fig. 3: mean +- 1 sigma over seeds of the episode reward (moving average), per algorithm.

    The paper does not say how its curves are smoothed; a trailing mean over ``smooth``
    episodes (default 50) is applied per run before averaging over seeds.
    """
    fig, (ax, ax2) = subplots(1, 2, figsize=(12, 4.5), gridspec_kw={"width_ratios": [2, 1]})
    for algo, runs in sweep.items():
        n = min(len(r["reward"]) for r in runs)
        label = "DQN" if algo == "dqn" else f"LATR (ir={algo.removeprefix('latr_ir')})"
        line = plot_reward_band(ax, runs, smooth, f"{label}, {len(runs)} runs", lw=2, alpha=0.2)
        ep = np.arange(1, n + 1)
        if algo != "dqn":
            req = np.stack([np.nancumsum(r["requested"][:n]) for r in runs]).mean(axis=0)
            ax2.plot(ep, req, color=line.get_color(), lw=2, label=label)
    ax.set(
        xlabel="episode",
        ylabel=f"reward (moving average over {smooth} episodes)",
        ylim=(-1.05, 1.05),
        title="Inverted pendulum: learning curves (mean ± 1σ over seeds)",
    )
    ax.legend(loc="upper left", fontsize=8)
    ax.grid(alpha=0.3)
    paper = " / ".join(f"{v}" for k, v in PAPER_REQUESTS.items() if k != "dqn")
    ax2.set(
        xlabel="episode",
        ylabel="teaching requests (cumulative, mean)",
        title=f"Teaching requests\n(paper's totals for ir = 0.5 / 1 / 10: {paper})",
    )
    ax2.title.set_fontsize(9)
    ax2.grid(alpha=0.3)
    ax2.legend(loc="upper left")
    fig.tight_layout()
    save_figure(fig, path)


def requests_summary(out: Path, settings: PendulumSettings) -> str:
    """Table I as plain text for the terminal."""
    sweep = load_sweep(out, settings)
    rows = table1_rows(sweep, settings) if sweep else []
    return (
        "\n".join(
            f"{r['algorithm']:>12}: runs {r['runs']:>2}, requests {r['requests_mean']} "
            f"(paper {'n/a' if r['paper_requests'] == '' else r['paper_requests']}), "
            f"success {r['success_rate']}"
            for r in rows
        )
        or "no finished runs"
    )


__all__ = [
    "ENV_ID",
    "PAPER_EPISODES",
    "PAPER_REQUESTS",
    "PendulumSettings",
    "RunKey",
    "algo_name",
    "load_settings",
    "load_sweep",
    "plot_fig3",
    "requests_summary",
    "settings_from_dict",
    "table1_markdown",
    "table1_rows",
    "write_results",
]
