"""How often checkTeaching asks: Table I's request counts as a function of the success rate.

Table I counts the teaching requests of whole runs, so it depends on the learning curves as
much as on ir. This study separates the two. It replays the trigger of Algorithm 2
(:meth:`latr.core.trigger.TeachingTrigger.replay`) on

- *stationary* reward sequences: 750 episodes of +1 (success, probability p) or -1, the
  pendulum's episode rewards, for p from 0 to 1; and
- the *measured* reward sequences of a finished pendulum sweep (``latr reproduce pendulum``),
  judged again under each rule. Under the rule the sweep ran with, the replay must give the
  logged count exactly (a check of the logs); under another rule it tells what that rule
  would have asked on the same rewards, ignoring that fewer teachings change what follows.

Both comparisons are shown: Algorithm 2's ``<=`` and the strict ``<`` (``strict=True``), which
differ exactly at ties, frequent with +-1 rewards. Output::

    OUT/trigger.csv, OUT/trigger.md     requests per (rule, comparison, ir, p); measured runs
    OUT/trigger.png                     the curves with the paper's Table I and the runs
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from latr.core.trigger import RULES, Rule, TeachingTrigger
from latr.experiments.figures import pyplot, save_figure
from latr.experiments.files import check_writable_dir, read_json_object, write_text_atomic
from latr.experiments.pendulum_results import load_settings
from latr.experiments.runner import read_episodes
from latr.experiments.tables import markdown_row, markdown_table, write_rows_csv
from latr.learners.sb3 import LATRConfig

PAPER_REQUESTS_BY_IR = {0.5: 1.6, 1.0: 59.3, 10.0: 148.0}
"""Table I of the paper (LATR rows), keyed by ir."""

COMPARISONS = {"<=": False, "<": True}
"""Name of each comparison and its ``strict`` flag."""


@dataclass(frozen=True)
class TriggerStudySettings:
    """The stationary part of the study.

    Attributes:
        episodes: episodes per sequence (paper IV-A: 750).
        window: k (paper: 5).
        interval: m (paper: 5).
        irs: the improve thresholds (paper: 0.5, 1.0, 10.0).
        success_rates: the probabilities p of a +1 episode.
        sequences: random sequences per p.
        seed: seed of the sequences.
    """

    episodes: int = 750
    window: int = 5
    interval: int = 5
    irs: tuple[float, ...] = (0.5, 1.0, 10.0)
    success_rates: tuple[float, ...] = tuple(round(x, 2) for x in np.linspace(0.0, 1.0, 21))
    sequences: int = 500
    seed: int = 0

    def __post_init__(self) -> None:
        if self.episodes < 1 or self.sequences < 1:
            raise ValueError("episodes and sequences must be >= 1")
        if not self.success_rates or any(not 0.0 <= p <= 1.0 for p in self.success_rates):
            raise ValueError(f"success rates must lie in [0, 1], got {self.success_rates}")

    def trigger(self, ir: float, rule: Rule, comparison: str) -> TeachingTrigger:
        """The trigger of one curve."""
        return TeachingTrigger(self.window, ir, self.interval, rule, COMPARISONS[comparison])


def stationary_rows(settings: TriggerStudySettings) -> list[dict[str, Any]]:
    """Mean and sd of the requests per run on i.i.d. +-1 rewards, per (rule, comparison, ir, p)."""
    rng = np.random.default_rng(settings.seed)
    rows = []
    for p in settings.success_rates:
        rewards = np.where(rng.random((settings.sequences, settings.episodes)) < p, 1.0, -1.0)
        for rule in RULES:
            for comparison in COMPARISONS:
                for ir in settings.irs:
                    counts = settings.trigger(ir, rule, comparison).replay(rewards).sum(axis=1)
                    rows.append(
                        {
                            "rule": rule,
                            "comparison": comparison,
                            "ir": ir,
                            "success_rate": p,
                            "requests_mean": round(float(counts.mean()), 3),
                            "requests_sd": round(float(counts.std()), 3),
                        }
                    )
    return rows


def measured_rows(sweep: Path) -> list[dict[str, Any]]:
    """Each finished LATR run of a sweep: logged requests and the replay under every rule.

    Raises:
        ValueError: a run whose replay under its own rule differs from its log, or a corrupt
            ``summary.json`` or ``episodes.csv`` (named).
    """
    rows = []
    for summary_file in sorted(sweep.glob("runs/*/seed*/summary.json")):
        latr = read_json_object(summary_file).get("latr")
        if not latr:
            continue  # plain DQN: never asks
        try:
            own = LATRConfig.from_dict(latr).trigger
        except (ValueError, TypeError, KeyError, AttributeError) as err:
            raise ValueError(f"{summary_file}: 'latr' is not LATR's parameters ({err!r})") from err
        ep = read_episodes(summary_file.parent)
        row: dict[str, Any] = {
            "run": str(summary_file.parent.relative_to(sweep)),
            "ir": own.improve_threshold,
            "success_rate": round(float(np.mean(ep["success"])), 4),
            "requests_logged": int(np.nansum(ep["requested"])),
        }
        replayed = int(own.replay(ep["reward"]).sum())
        if replayed != row["requests_logged"]:
            raise ValueError(
                f"{summary_file.parent}: replaying its trigger gives {replayed} requests, "
                f"the log has {row['requests_logged']}"
            )
        for rule in RULES:
            for comparison, strict in COMPARISONS.items():
                trig = replace(own, rule=rule, strict=strict)
                row[f"replay_{rule}_{comparison}"] = int(trig.replay(ep["reward"]).sum())
        rows.append(row)
    return rows


def run_study(
    out: str | Path,
    sweep: str | Path | None = None,
    settings: TriggerStudySettings | None = None,
    command: str = "",
) -> Path:
    """Write ``trigger.csv``, ``trigger.md`` and ``trigger.png`` into ``out``.

    Args:
        out: output directory.
        sweep: a pendulum sweep directory whose finished runs are replayed (optional).
        settings: the stationary part.
        command: the command line, quoted at the top of ``trigger.md``.
    """
    settings = settings or TriggerStudySettings()
    out = Path(out)
    check_writable_dir(out)
    if sweep is not None:
        load_settings(Path(sweep))  # a sweep directory, with valid settings
    stationary = stationary_rows(settings)
    measured = measured_rows(Path(sweep)) if sweep is not None else []
    out.mkdir(parents=True, exist_ok=True)
    write_rows_csv(out / "trigger.csv", stationary)
    if measured:
        write_rows_csv(out / "trigger_runs.csv", measured)
    write_text_atomic(out / "trigger.md", study_markdown(stationary, measured, settings, command))
    plot_study(stationary, measured, settings, out / "trigger.png")
    return out


def _curve(rows: list[dict[str, Any]], rule: str, comparison: str, ir: float) -> np.ndarray:
    sel = [r for r in rows if (r["rule"], r["comparison"], r["ir"]) == (rule, comparison, ir)]
    return np.array([[r["success_rate"], r["requests_mean"], r["requests_sd"]] for r in sel])


def study_markdown(
    stationary: list[dict[str, Any]],
    measured: list[dict[str, Any]],
    settings: TriggerStudySettings,
    command: str = "",
) -> str:
    """The study's tables as Markdown."""
    checks = int(settings.trigger(np.inf, "paper", "<=").replay(np.ones(settings.episodes)).sum())
    lines = [
        "# Teaching requests of checkTeaching on +-1 episode rewards",
        "",
        *([f"`{command}`", ""] if command else []),
        f"Mean requests in {settings.episodes} episodes (k = {settings.window}, "
        f"m = {settings.interval}: {checks} checks) over {settings.sequences} sequences of "
        "i.i.d. episode rewards, +1 with probability p (the success rate), else -1.",
        "Paper's Table I: " + ", ".join(f"ir = {k}: {v}" for k, v in PAPER_REQUESTS_BY_IR.items()),
        "",
    ]
    for rule in RULES:
        head = [f"ir = {ir}, {c}" for c in COMPARISONS for ir in settings.irs]
        curves = [_curve(stationary, rule, c, ir) for c in COMPARISONS for ir in settings.irs]
        cells = (
            [f"{p:.2f}", *(f"{c[i, 1]:.1f}" for c in curves)]
            for i, p in enumerate(settings.success_rates)
        )
        lines += [f"## rule = {rule}", "", *markdown_table(["p", *head], cells), ""]
    if measured:
        keys = [f"replay_{r}_{c}" for r in RULES for c in COMPARISONS]
        lines += [
            "## Finished runs of the sweep, replayed",
            "",
            "`logged`: the requests the run made (rule = paper, <=; the replay under that rule "
            "matches every log exactly). The other columns judge the same reward sequence under "
            "another rule; they ignore that fewer or more teachings would have changed the "
            "rewards that follow.",
            "",
            *markdown_table(["ir", "runs", "success rate", "logged", *keys], []),
        ]
        for ir in sorted({r["ir"] for r in measured}):
            sel = [r for r in measured if r["ir"] == ir]
            vals = [np.mean([r[k] for r in sel]) for k in keys]
            lines.append(
                markdown_row(
                    [
                        ir,
                        len(sel),
                        f"{np.mean([r['success_rate'] for r in sel]):.3f}",
                        f"{np.mean([r['requests_logged'] for r in sel]):.1f}",
                        *(f"{v:.1f}" for v in vals),
                    ]
                )
            )
        lines.append("")
    return "\n".join(lines)


def plot_study(
    stationary: list[dict[str, Any]],
    measured: list[dict[str, Any]],
    settings: TriggerStudySettings,
    path: Path,
) -> None:
    """One panel per comparison (rule = paper): requests vs success rate, paper's, runs."""
    plt = pyplot()
    fig, axes = plt.subplots(1, len(COMPARISONS), figsize=(11, 4.2), sharey=True)
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for ax, comparison in zip(axes, COMPARISONS, strict=True):
        for color, ir in zip(colors, settings.irs, strict=False):
            c = _curve(stationary, "paper", comparison, ir)
            ax.plot(c[:, 0], c[:, 1], color=color, label=f"ir = {ir}, i.i.d. +-1 rewards")
            ax.fill_between(c[:, 0], c[:, 1] - c[:, 2], c[:, 1] + c[:, 2], color=color, alpha=0.15)
            if ir in PAPER_REQUESTS_BY_IR:
                ax.axhline(PAPER_REQUESTS_BY_IR[ir], color=color, ls="--", lw=1)
            runs = [r for r in measured if r["ir"] == ir]
            if runs:
                ax.scatter(
                    [r["success_rate"] for r in runs],
                    [r[f"replay_paper_{comparison}"] for r in runs],
                    color=color,
                    marker="o" if comparison == "<=" else "x",
                    s=22,
                    zorder=3,
                    label=f"ir = {ir}, sweep runs"
                    + (" (logged)" if comparison == "<=" else " (rewards replayed)"),
                )
        title = (
            "R_k;0 / R_2k;k <= ir (Algorithm 2); dots: logged requests of the sweep's runs"
            if comparison == "<="
            else "R_k;0 / R_2k;k < ir (strict); crosses: the runs' rewards replayed"
        )
        ax.set_title(title, fontsize=9)
        ax.set_xlabel("success rate p (episode reward +1 with p, else -1)")
        ax.grid(alpha=0.3)
    axes[0].set_ylabel(f"teaching requests in {settings.episodes} episodes")
    axes[0].legend(fontsize=7, loc="lower center")
    fig.suptitle("checkTeaching's requests (dashed: the paper's Table I)", fontsize=10)
    fig.tight_layout()
    save_figure(fig, path)
