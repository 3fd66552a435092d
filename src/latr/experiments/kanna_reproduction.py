"""Reproduction of the planer experiment (paper IV-C: Fig. 11 and the 32 teaching requests).

LATR trained "for 400 episodes" (IV-C-2), here on ``latr/Kanna-v0`` (one pull
of 60 frames per episode, +1 when the simulated expert judges the stroke handled correctly, -1
when not), LATR taught by :class:`latr.teachers.kinesthetic_kanna.KannaTeacher` (a simulated
person pushing on the arms; rejected teachings are not stored). The paper ran LATR only; a DQN
run of the same budget, LATR's own update rule with the same networks, shows what the teaching
adds.

Output directory layout::

    DIR/settings.json                 every setting: the sweep's, LATR's, DQN's, the env's, the
                                      person's
    DIR/runs/<algo>/seed<N>/          one run (latr.experiments.runner), resumable; its
                                      episodes.csv has the shaving per stroke
                                      (stroke.shaving_length [m]) and falls as extra columns
    DIR/fig11.png                     success ratio, moving average over 100 episodes
    DIR/summary.csv, DIR/summary.md   per run / per algorithm: requests, taught, rejected
                                      teachings, the final success ratio, early and late

"Other parameters in the LATR were the same as in the hacksaw experiment" (IV-C-1): k = m = 5,
ir = 1, N_demo_ini = 10, r_d = 2 (:class:`latr.experiments.hacksaw_reproduction.HacksawSettings`).
The paper gives no DQN hyper-parameters for the kanna; the choices are in :class:`KannaSettings`,
each with its reason. Runs go to parallel worker processes and resume as in
:mod:`latr.experiments.sweep`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from latr.envs.tools.kanna import KannaConfig
from latr.experiments import sweep
from latr.experiments.figures import save_figure, subplots
from latr.experiments.files import check_writable_dir, read_json_object, write_text_atomic
from latr.experiments.hacksaw_reproduction import LATR_KEYS, _last, _mean, hacksaw_latr
from latr.experiments.latr_settings import settings_dict
from latr.experiments.runner import DQNSettings
from latr.experiments.sweep import RunKey, plot_reward_band
from latr.experiments.tables import markdown_row, markdown_table, mean_sd_rows, write_rows_csv
from latr.learners.sb3 import LATRConfig
from latr.teachers.kinesthetic_kanna import KannaPerson

ENV_ID = "latr/Kanna-v0"
EXPERIMENT = "kanna"
"""The ``experiment`` entry of a kanna sweep's ``settings.json``."""
PAPER_REQUESTS = 32
"""Paper IV-C-2: "the robot asked for teaching 32 times" in 400 episodes."""
PAPER_EPISODES = 400
"""Episodes of the paper's run (IV-C-1)."""
ALGOS = ("dqn", "latr")
"""Directory names of the two algorithms."""
INFO_KEYS = ("stroke.shaving_length", "stroke.mean_thickness", "stroke.fell")
"""The env's ``info`` at each stroke's end logged per episode: the length shaved [m], the mean
shaving thickness [m] and whether the robot fell."""


def kanna_latr() -> LATRConfig:
    """LATR on the kanna: the hacksaw's (``hacksaw_reproduction.hacksaw_latr``).

    Paper IV-C-1: "other parameters in the LATR were the same as in the hacksaw experiment":
    k = m = 5, ir = 1, Algorithm 2's ratio with ``<=`` (as for the pendulum's +-1 rewards: a
    window's mean of -1 .. +1; the zero and negative cases as :mod:`latr.core.trigger` defines),
    N_demo_ini = 10, r_d = 2, the estimator's labels.
    """
    return hacksaw_latr()


def kanna_dqn() -> DQNSettings:
    """The DQN of both algorithms (module docstring; the reasons in :class:`KannaSettings`)."""
    return replace(DQNSettings(), gamma=0.99, learning_starts=300, n_steps=20)


@dataclass(frozen=True)
class KannaSettings:
    """The run of paper IV-C and every choice the paper leaves open for it."""

    episodes: int = PAPER_EPISODES
    """Episodes per run (paper: 400)."""
    seeds: int = 3
    """Runs per algorithm (paper: one run); run i uses seed ``first_seed + i``. Three, as the
    hacksaw's, so that the figure shows a spread and the counts a standard deviation."""
    include_dqn: bool = True
    """Also run the DQN baseline (not in the paper; the issue's comparison)."""
    latr: LATRConfig = field(default_factory=lambda: kanna_latr())
    """LATR's parameters (:func:`kanna_latr`: the hacksaw's); each run sets its own seed (LATR's
    and the estimator's)."""
    dqn: DQNSettings = field(default_factory=kanna_dqn)
    """Q-learning of both algorithms (not given for the kanna): the pendulum's network and
    optimiser (150-150 tanh, Adam 1e-3, epsilon 0.2) with gamma 0.99, not 0.95: the verdict comes
    only at a stroke's 60th frame, and 0.95^59 = 0.05 would leave the first frames almost no
    trace of it (0.99^59 = 0.55). ``learning_starts`` 300 frames: 5 strokes of random actions.
    ``n_steps`` 20: the updates, from the replay and from D_demo, bootstrap 20 frames ahead
    (SB3's n-step returns). The
    paper's DQN target is one-step; here, with 60 frames of barely changing states between a
    pull's start and its verdict, the one-step target's values diverged (``max Q(s_0)`` past 20
    for returns within +-1) and neither learner learned (``docs/results/kanna/one_step``);
    ``--n-steps 1`` runs it."""
    env: KannaConfig = field(default_factory=KannaConfig)
    """The task (``latr/Kanna-v0``)."""
    person: KannaPerson = field(default_factory=KannaPerson)
    """The simulated person who teaches (:mod:`latr.teachers.kinesthetic_kanna`)."""
    first_seed: int = 0
    """Seed of the first run of each algorithm."""
    smooth: int = 100
    """Moving average of Fig. 11 [episodes] (paper: the success ratio over 100 episodes)."""
    early_episodes: int = 100
    """``summary.csv``'s early phase: episodes 1-100."""
    final_episodes: int = 100
    """The final success ratio: over the last 100 episodes (the end of Fig. 11's curve)."""

    def __post_init__(self) -> None:
        for name in ("episodes", "seeds", "smooth", "early_episodes", "final_episodes"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise ValueError(f"{name} must be an integer >= 1, got {value!r}")
        if isinstance(self.first_seed, bool) or not isinstance(self.first_seed, int):
            raise ValueError(f"first_seed must be an integer >= 0, got {self.first_seed!r}")
        if self.first_seed < 0:
            raise ValueError(f"first_seed must be an integer >= 0, got {self.first_seed!r}")
        if not isinstance(self.latr, LATRConfig):
            raise ValueError(f"latr must be a LATRConfig, got {self.latr!r}")
        self.latr_config(self.first_seed)

    @classmethod
    def quick(cls) -> KannaSettings:
        """A small version: 1 seed x 8 episodes, k = 1 and m = 4 so that a teaching can come."""
        return cls(
            episodes=8,
            seeds=1,
            latr=kanna_latr().with_params(window=1, interval=4),
            dqn=replace(kanna_dqn(), learning_starts=120),
            smooth=4,
            early_episodes=4,
            final_episodes=4,
        )

    def latr_config(self, seed: int) -> LATRConfig:
        """LATR's parameters for the run of ``seed``: ``latr`` with the run's seeds."""
        estimator = replace(self.latr.estimator, seed=seed)
        return self.latr.with_params(seed=seed, estimator=estimator)

    def runs(self) -> list[RunKey]:
        """All runs, seed-major so that partial results cover both algorithms."""
        algos = [a for a in ALGOS if a != "dqn" or self.include_dqn]
        return [RunKey(a, self.first_seed + i) for i in range(self.seeds) for a in algos]

    def to_dict(self) -> dict[str, Any]:
        """JSON-able form, LATR's values beside the sweep's (``inf`` written as ``"inf"``)."""
        return settings_dict(self, LATR_KEYS, ("seed",))


def _run_worker(
    key: RunKey, settings: KannaSettings, out: str, progress: Any | None
) -> dict[str, Any]:
    """Worker process body: one run of the sweep."""
    from latr.teachers.kinesthetic_kanna import KannaTeacher

    latr = key.algo == "latr"
    teacher = KannaTeacher(settings.env, settings.person) if latr else None
    return sweep.tool_run(key, settings, out, progress, ENV_ID, INFO_KEYS, teacher)


def _finished_line(key: RunKey, summary: dict[str, Any]) -> str:
    return (
        f"{key.algo} seed {key.seed}: success {summary['success_rate']:.2f}, "
        f"requests {summary['requests']} ({summary['taught']} taught), "
        f"{summary['wall_time_s'] / 60:.1f} min"
    )


def reproduce(
    out: str | Path,
    settings: KannaSettings | None = None,
    workers: int | None = None,
    show_progress: bool = True,
    cluster: str | None = None,
) -> Path:
    """Run (or resume) the sweep and write Fig. 11 and the summary into ``out``.

    Args:
        out: output directory.
        settings: the sweep (default: ``KannaSettings()``).
        workers: parallel processes, >= 1 (default: the number of CPUs).
        show_progress: draw rich progress bars.
        cluster: None: a pool of worker processes; ``"local"`` or an address: the runs as Ray
            tasks (:func:`latr.experiments.sweep.run_all`), the same results and layout.

    Raises:
        ValueError: bad ``workers``; ``out`` cannot be written, or holds another sweep or a
            corrupt ``settings.json``. Nothing is written then.
    """
    settings = settings or KannaSettings()
    out = Path(out)
    workers = sweep.check_workers(workers)
    check_writable_dir(out)
    wanted = {
        "experiment": EXPERIMENT,
        **settings.to_dict(),
        "warmup_actions": sweep.WARMUP_ACTIONS,
    }
    sweep.claim_and_run(
        out,
        wanted,
        "a sweep with other settings",
        settings.runs(),
        _run_worker,
        (settings,),
        settings.episodes,
        workers,
        show_progress,
        _finished_line,
        cluster,
    )
    write_results(out, settings)
    return out


# ---- results -----------------------------------------------------------------------------
Sweep = dict[str, list[tuple[int, dict[str, np.ndarray]]]]
"""Per algorithm, ``(seed, episode columns)`` of each finished run."""


def write_results(out: Path, settings: KannaSettings) -> int:
    """Write ``fig11.png``, ``summary.csv`` and ``summary.md`` from the finished runs in ``out``.

    Returns:
        The number of finished runs (nothing is written when there is none).
    """
    runs: Sweep = sweep.finished_runs(settings.runs(), out)
    if not runs:
        return 0
    rows = summary_rows(runs, settings)
    write_rows_csv(out / "summary.csv", rows)
    write_text_atomic(out / "summary.md", summary_markdown(rows, settings))
    plot_fig11(runs, settings, out / "fig11.png")
    return sum(len(r) for r in runs.values())


def _requests_by(r: dict[str, np.ndarray], episode: int) -> int:
    n = min(episode, len(r["requested"]))
    return int(np.nansum(r["requested"][:n]))


def _peak(success: np.ndarray, window: int) -> float:
    """Highest success ratio over ``window`` consecutive episodes (Fig. 11's curve at its top)."""
    x = np.nan_to_num(np.asarray(success, dtype=float))
    w = min(window, len(x))
    return round(float(np.convolve(x, np.ones(w) / w, mode="valid").max()), 4) if w else math.nan


def summary_rows(runs: Sweep, settings: KannaSettings) -> list[dict[str, Any]]:
    """One row per finished run (the columns of ``summary.csv``).

    ``final_success`` is the success ratio over the last ``final_episodes`` episodes (the end of
    Fig. 11's moving average), ``peak_success`` the highest ratio over ``smooth`` consecutive
    episodes (the curve's top), ``early_success`` over episodes 1 .. ``early_episodes``;
    ``requests`` counts teaching requests, ``taught`` the stored teachings and
    ``rejected_teachings`` those the person rejected; ``shaving_*_mm`` the mean length shaved
    per stroke; ``demo_accuracy`` the estimator's agreement with the person's hidden press
    changes at the run's end (LATR only).
    """
    rows = []
    for algo, algo_runs in runs.items():
        for seed, r in algo_runs:
            n = len(r["episode"])
            early = slice(0, min(settings.early_episodes, n))
            final = slice(max(0, n - settings.final_episodes), n)
            latr = algo == "latr"
            requested = np.nansum(r["requested"]) if latr else 0.0
            taught = np.nansum(r["taught"]) if latr else 0.0
            shaving = r.get("stroke.shaving_length", np.full(n, np.nan)) * 1e3
            fell = r.get("stroke.fell", np.full(n, np.nan))
            rows.append(
                {
                    "algorithm": algo,
                    "seed": seed,
                    "episodes": n,
                    "requests": int(requested),
                    "taught": int(taught),
                    "rejected_teachings": int(requested - taught),
                    "requests_by_200": _requests_by(r, 200) if latr else 0,
                    "early_success": _mean(r["success"][early]),
                    "final_success": _mean(r["success"][final]),
                    "peak_success": _peak(r["success"], settings.smooth),
                    "success_rate": _mean(r["success"]),
                    "shaving_early_mm": _mean(shaving[early]),
                    "shaving_final_mm": _mean(shaving[final]),
                    "falls": int(np.nansum(fell)),
                    "demo_accuracy": _last(r["demo_accuracy"]) if latr else "",
                    "s_per_episode": round(float(r["wall_time"][-1]) / n, 3),
                }
            )
    return rows


SUMMARY_COLUMNS = (
    ("requests", "requests"),
    ("taught", "taught"),
    ("rejected_teachings", "rejected teachings"),
    ("early_success", "success, early"),
    ("peak_success", "success, best 100"),
    ("final_success", "success, final"),
    ("shaving_early_mm", "shaving [mm], early"),
    ("shaving_final_mm", "shaving [mm], final"),
    ("falls", "falls"),
    ("demo_accuracy", "estimator accuracy"),
    ("s_per_episode", "s / episode"),
)
"""Columns of ``summary.md``: mean +- sd over the runs of each algorithm."""


def summary_markdown(rows: Sequence[dict[str, Any]], settings: KannaSettings) -> str:
    """The per-algorithm means of ``summary.csv`` as Markdown, the paper's numbers beside."""
    lines = [
        "# Kanna (paper IV-C): LATR and DQN",
        "",
        f"{settings.seeds} seeds x {settings.episodes} episodes planned per algorithm; `runs` is "
        f"how many have finished. Success: the simulated expert's verdict per stroke; early = "
        f"episodes 1-{settings.early_episodes}, final = the last {settings.final_episodes}; "
        f"mean +- sd over runs. Paper (one LATR run of {PAPER_EPISODES} episodes): "
        f"{PAPER_REQUESTS} requests.",
        "",
        *markdown_table(["algorithm", "runs", *(t for _, t in SUMMARY_COLUMNS)], []),
    ]
    for cells in mean_sd_rows(rows, [key for key, _ in SUMMARY_COLUMNS]):
        lines.append(markdown_row(cells))
    return "\n".join(lines) + "\n"


def plot_fig11(runs: Sweep, settings: KannaSettings, path: Path) -> None:
    """Fig. 11: the success ratio's moving average over ``smooth`` episodes, mean +- 1 sigma.

    Ticks below the curves mark the episodes in which LATR requested a teaching (all runs).
    """
    smooth = min(settings.smooth, min(len(r["success"]) for rs in runs.values() for _, r in rs))
    fig, ax = subplots(figsize=(9, 4.5))
    for algo in ALGOS:
        if algo not in runs:
            continue
        cols = [r for _, r in runs[algo]]
        learner = "Double DQN" if settings.dqn.double else "DQN"
        if settings.dqn.n_steps > 1:
            learner += f" ({settings.dqn.n_steps}-step)"
        name = learner if algo != "latr" else "LATR" if learner == "DQN" else f"LATR over {learner}"
        label = f"{name}, {len(cols)} runs"
        if algo == "latr":
            requests = np.mean([np.nansum(r["requested"]) for r in cols])
            label += f", {requests:.1f} requests"
        line = plot_reward_band(ax, cols, smooth, label, column="success")
        if algo == "latr":
            for i, r in enumerate(cols):
                ep = np.flatnonzero(np.nan_to_num(r["requested"]) > 0) + 1
                ax.plot(ep, np.full(len(ep), -0.04 - 0.025 * i), "|", color=line.get_color(), ms=6)
    paper = (
        f" (paper: one LATR run, {PAPER_REQUESTS} requests)"
        if settings.episodes == PAPER_EPISODES
        else ""
    )
    ax.set(
        xlabel="episode",
        ylabel=f"success ratio (moving average over {smooth} episodes)",
        ylim=(-0.05 - 0.025 * settings.seeds, 1.0),
        title=f"Kanna: success ratio while learning, mean ± 1σ over runs{paper}",
    )
    ax.title.set_fontsize(10)
    ax.legend(loc="upper left", fontsize=8)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    save_figure(fig, path)


def results_settings(path: str | Path) -> KannaSettings:
    """The settings :func:`write_results` needs, read from a sweep's ``settings.json``.

    Raises:
        ValueError: the file is not a kanna sweep's settings.
    """
    file = Path(path) / "settings.json"
    d = read_json_object(file)
    try:
        if d.get("experiment") != EXPERIMENT:
            raise ValueError(f"experiment is {d.get('experiment')!r}")
        return KannaSettings(
            episodes=d["episodes"],
            seeds=d["seeds"],
            first_seed=d["first_seed"],
            include_dqn=bool(d["include_dqn"]),
            smooth=d["smooth"],
            early_episodes=d["early_episodes"],
            final_episodes=d["final_episodes"],
        )
    except (KeyError, TypeError, ValueError) as err:
        raise ValueError(f"{file} is not a kanna sweep's settings ({err})") from err


__all__ = [
    "ALGOS",
    "INFO_KEYS",
    "PAPER_REQUESTS",
    "KannaSettings",
    "reproduce",
    "results_settings",
    "summary_rows",
    "write_results",
]
