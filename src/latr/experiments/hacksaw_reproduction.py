"""Reproduction of the hacksaw experiment (paper IV-B: Fig. 8 and the 17 teaching requests).

"We conducted three sets of 110 episodes training each on LATR and DQN" (IV-B-1): here on
``latr/Hacksaw-v0`` (one push and pull of 80 frames per episode, the reward the frames judged
expert-like), LATR taught by :class:`latr.teachers.kinesthetic.KinestheticTeacher` (a simulated
person pushing on the forearms; failed teachings are not stored) and DQN as LATR's own update
rule with the same networks and hyper-parameters (paper IV-A-1: "the policy update algorithm of
LATR was set in the same way as DQN").

Output directory layout::

    DIR/settings.json                 every setting: the sweep's, LATR's, DQN's, the env's, the
                                      person's, and the classifier weights' SHA-256
    DIR/runs/<algo>/seed<N>/          one run (latr.experiments.runner), resumable; its
                                      episodes.csv has the cut depth per stroke (depth_gain [m]),
                                      the oracle's good frames and falls as extra columns
    DIR/fig8.png                      reward, moving average over 10 episodes, mean +- 1 sigma
    DIR/summary.csv, DIR/summary.md   per run / per algorithm: requests, taught, failed
                                      teachings, reward and cut depth early and late, success

The paper gives no ir, N_demo_ini, r_d, DQN hyper-parameters or network for this task; the
choices are in :class:`HacksawSettings`, each with its reason. Runs go to parallel worker
processes and resume as in :mod:`latr.experiments.pendulum_sweep` (:mod:`latr.experiments.sweep`).
"""

from __future__ import annotations

import hashlib
import json
import math
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from latr.core.estimator import EstimatorConfig
from latr.envs.tools.hacksaw import HacksawConfig
from latr.experiments import sweep
from latr.experiments.figures import save_figure, subplots
from latr.experiments.files import check_writable_dir, read_json_object, write_text_atomic
from latr.experiments.latr_settings import settings_dict
from latr.experiments.runner import DQNSettings
from latr.experiments.sweep import RunKey, plot_reward_band
from latr.experiments.tables import markdown_row, markdown_table, mean_sd_rows, write_rows_csv
from latr.learners.sb3 import LATRConfig
from latr.teachers.kinesthetic import PersonModel

ENV_ID = "latr/Hacksaw-v0"
PAPER_REQUESTS = 17.0
"""Paper IV-B-3: "the robot asked humans for teaching 17 times on average" (110 episodes)."""
PAPER_EPISODES = 110
"""Episodes per run in the paper (IV-B-1)."""
PAPER_SEEDS = 3
"""Runs per algorithm in the paper (IV-B-1: "three sets")."""
ALGOS = ("dqn", "latr")
"""Directory names of the two algorithms."""
INFO_KEYS = ("depth_gain", "stroke.oracle_reward", "stroke.fell")
"""The env's ``info`` at each stroke's end logged per episode: the cut depth [m], the frames that
cut well by the cutting model's oracle (the ground truth whichever judge gives the reward), and
whether the robot fell."""
EXPERIMENT = "hacksaw"
BASELINE_SEED = 10_000
"""First environment seed of the ``F_def`` baseline strokes."""
"""The ``experiment`` entry of a hacksaw sweep's ``settings.json``."""


def hacksaw_dqn() -> DQNSettings:
    """The DQN of both algorithms: the pendulum's (paper IV-A-1), warm-up of 5 strokes."""
    return replace(DQNSettings(), learning_starts=400)


def hacksaw_latr() -> LATRConfig:
    """LATR on the hacksaw; the paper gives no ir, N_demo_ini or r_d for this task.

    - ir = 1.0, the pendulum's middle value: ask whenever the mean reward of the last k
      strokes is not above that of the k + 1 before, i.e. whenever the robot stopped improving,
      the paper's motivation for a request. The paper's 17 requests of at most 20 possible
      checks (e = 15, 20, ..., 110 with k = m = 5) say its robot asked at about 85 % of the
      checks; ir = 1 asks at a plateau about half the time, so expect fewer (``--ir 10`` asks
      at every check).
    - k = m = 5 (paper IV-A; IV-C: "other parameters in the LATR were the same as in the
      hacksaw experiment", read as the pendulum's).
    - rule: Algorithm 2's ratio (:mod:`latr.core.trigger`). Stroke rewards are counts of 0-80
      frames, never negative, so the ratio keeps its meaning; ``<=`` as printed (ties are rare
      with 0-80 rewards).
    - N_demo_ini = 10, the pendulum's: 10 demonstration updates per frame after a teaching, 11
      updates a frame in all, about 15 ms of the 20 ms frame with the 150-150 network
      (``latr bench``): what fits the paper's 50 Hz learning frame.
    - r_d = 2: N_demo falls from 10 to 0 in 5 episodes, so one teaching's updates end when the
      next check (m = 5) comes.
    - demonstration updates also during SB3's warm-up; no teaching can come that early with
      k = m = 5.
    - demonstrations labelled by the estimator (Algorithm 4); ``demo_labels="hidden"`` is an
      ablation with the simulated person's true force changes (what LATR would learn with a
      perfect estimator).
    - the estimator of paper IV-A-1: one hidden layer of 100 ReLU, Adam 1e-3.

    These are :class:`LATRConfig`'s defaults.
    """
    return LATRConfig()


@dataclass(frozen=True)
class HacksawSettings:
    """The sweep of paper IV-B and every choice the paper leaves open for it."""

    episodes: int = PAPER_EPISODES
    """Episodes per run (paper: 110)."""
    seeds: int = PAPER_SEEDS
    """Runs per algorithm (paper: three sets); run i uses seed ``first_seed + i``."""
    include_dqn: bool = True
    """Also run the DQN baseline (paper: yes)."""
    latr: LATRConfig = field(default_factory=lambda: hacksaw_latr())
    """LATR's parameters (:func:`hacksaw_latr`, each choice with its reason); each run sets its
    own seed (LATR's and the estimator's)."""
    dqn: DQNSettings = field(default_factory=hacksaw_dqn)
    """Q-learning of both algorithms (not given for the hacksaw): the pendulum's (paper IV-A-1,
    "LATR and DQN shares the same network structures"), a 150-150 tanh Q-network, Adam 1e-3,
    epsilon 0.2, gamma 0.95: a horizon of ~20 frames (0.4 s), enough for a per-frame reward
    whose frames depend on the press of the few frames before. ``learning_starts`` 400 frames:
    5 strokes of random actions (SB3's warm-up) fill the replay buffer before the first
    update; the buffer (200 000) holds all 8 800 frames of a run; target copies every 100
    frames (1.25 strokes)."""
    env: HacksawConfig = field(default_factory=HacksawConfig)
    """The task (``latr/Hacksaw-v0``); its ``reward`` is the judge: the sound classifier by
    default, the paper's reward, and ``oracle`` on request (``--reward oracle``)."""
    person: PersonModel = field(default_factory=PersonModel)
    """The simulated person who teaches (:mod:`latr.teachers.kinesthetic`)."""
    first_seed: int = 0
    """Seed of the first run of each algorithm."""
    early_episodes: int = 40
    """``summary.csv``'s early phase: episodes 1-40 (the paper: LATR's reward "increases faster"
    from the 0th to the 80th episode)."""
    late_episodes: int = 20
    """``summary.csv``'s late phase: the last 20 episodes (the paper: both "converge to the same
    after around 90th episode")."""
    smooth: int = 10
    """Moving average of Fig. 8 [episodes] (paper: "in average over 10 episodes")."""
    baseline_strokes: int = 10
    """Strokes played on ``F_def`` alone (the action "keep both" every frame: the offline plan,
    no learning) for ``baseline.json``, the reference of "did learning raise the cut?"; 0: none.
    Environment seeds ``BASELINE_SEED + i``, apart from the runs'."""

    def __post_init__(self) -> None:
        for name in ("episodes", "seeds", "early_episodes", "late_episodes", "smooth"):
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
    def quick(cls) -> HacksawSettings:
        """A small version: 1 seed x 8 episodes, k = 1 and m = 4 so that a teaching can come.

        Two baseline strokes on ``F_def``.

        With the paper's k = m = 5 no request is possible before episode 15; here checks come at
        episodes 4 and 8, and updates start after 2 strokes (160 frames).
        """
        return cls(
            episodes=8,
            seeds=1,
            latr=hacksaw_latr().with_params(window=1, interval=4),
            dqn=replace(hacksaw_dqn(), learning_starts=160),
            baseline_strokes=2,
        )

    def latr_config(self, seed: int) -> LATRConfig:
        """LATR's parameters for the run of ``seed``: ``latr`` with the run's seeds."""
        estimator = replace(self.latr.estimator, seed=seed)
        return self.latr.with_params(seed=seed, estimator=estimator)

    # LATR's values by name, read-only (set them in ``latr``)
    @property
    def improve_threshold(self) -> float:
        """LATR's ir (``latr.trigger``)."""
        return self.latr.trigger.improve_threshold

    @property
    def window(self) -> int:
        """LATR's k (``latr.trigger``)."""
        return self.latr.trigger.window

    @property
    def interval(self) -> int:
        """LATR's m (``latr.trigger``)."""
        return self.latr.trigger.interval

    @property
    def rule(self) -> str:
        """The rule of checkTeaching (``latr.trigger``)."""
        return self.latr.trigger.rule

    @property
    def strict(self) -> bool:
        """Whether checkTeaching compares strictly (``latr.trigger``)."""
        return self.latr.trigger.strict

    @property
    def n_demo_ini(self) -> float:
        """N_demo_ini (``latr.schedule``)."""
        return self.latr.schedule.n_demo_ini

    @property
    def decay_ratio(self) -> float:
        """r_d (``latr.schedule``)."""
        return self.latr.schedule.decay_ratio

    @property
    def demo_updates_in_warmup(self) -> bool:
        """``latr.demo_updates_in_warmup``."""
        return self.latr.demo_updates_in_warmup

    @property
    def demo_labels(self) -> str:
        """``latr.demo_labels``."""
        return self.latr.demo_labels

    @property
    def estimator(self) -> EstimatorConfig:
        """``latr.estimator``."""
        return self.latr.estimator

    def runs(self) -> list[RunKey]:
        """All runs, seed-major so that partial results cover both algorithms."""
        algos = [a for a in ALGOS if a != "dqn" or self.include_dqn]
        return [RunKey(a, self.first_seed + i) for i in range(self.seeds) for a in algos]

    def to_dict(self) -> dict[str, Any]:
        """JSON-able form, LATR's values beside the sweep's (``inf`` written as ``"inf"``)."""
        return settings_dict(self, LATR_KEYS, ("seed",))


LATR_KEYS = (
    *("improve_threshold", "window", "interval", "rule", "strict", "n_demo_ini", "decay_ratio"),
    *("demo_updates_in_warmup", "demo_labels", "estimator"),
)
"""LATR's keys every hacksaw ``settings.json`` holds (:func:`latr_entries`)."""


PACKAGE_WEIGHTS = "package:latr/data/saw_classifier.pt"
"""How ``settings.json`` names the package's own classifier weights."""


def classifier_provenance(config: HacksawConfig) -> dict[str, Any] | None:
    """Where the sound classifier's weights are and their SHA-256 (None for the oracle reward).

    The classifier is loaded (and so checked) here, before any run starts.

    Raises:
        ValueError: the weights are missing or unusable; the message says how to regenerate
            them, or to use ``--reward oracle``.
    """
    if config.reward != "classifier":
        return None
    judge = _load_classifier(config.classifier_path)
    pt = getattr(judge, "path", None)
    if pt is None:  # pragma: no cover - a loader that does not say where its file was
        from latr.sound.classifier import package_weights

        pt = Path(config.classifier_path) if config.classifier_path else package_weights()
    pt = Path(pt)
    js = pt.with_suffix(".json")
    from latr.sound.classifier import package_weights

    # the package's own weights by name, not by where this checkout lies (the hashes identify
    # them), so that a sweep resumes from another clone
    shipped = pt.resolve() == package_weights().resolve()
    return {
        "path": PACKAGE_WEIGHTS if shipped else str(pt),
        "weights_sha256": hashlib.sha256(pt.read_bytes()).hexdigest(),
        "json_sha256": hashlib.sha256(js.read_bytes()).hexdigest() if js.is_file() else None,
    }


def _load_classifier(path: str | None) -> Any:
    """The saw classifier, or ValueError with its own regenerate hint."""
    from latr.envs.tools.hacksaw import HacksawError, load_judge
    from latr.sound.audio import SoundError

    try:
        from latr.sound.classifier import load_classifier
    except ImportError:  # pragma: no cover - a latr without the classifier
        try:
            return load_judge(path)
        except HacksawError as err:
            raise ValueError(str(err)) from err
    try:
        return load_classifier(path)
    except SoundError as err:
        raise ValueError(
            f"reward 'classifier' (the sound classifier, the paper's reward): {err}; or use the "
            "cutting model's judge (--reward oracle)"
        ) from err


def _run_worker(
    key: RunKey, settings: HacksawSettings, out: str, progress: Any | None
) -> dict[str, Any]:
    """Worker process body: one run of the sweep."""
    from latr.teachers.kinesthetic import KinestheticTeacher

    latr = key.algo == "latr"
    teacher = KinestheticTeacher(settings.env, settings.person) if latr else None
    return sweep.tool_run(key, settings, out, progress, ENV_ID, INFO_KEYS, teacher)


def _finished_line(key: RunKey, summary: dict[str, Any]) -> str:
    return (
        f"{key.algo} seed {key.seed}: mean reward {summary['mean_reward']:.1f}, "
        f"requests {summary['requests']} ({summary['taught']} taught), "
        f"{summary['wall_time_s'] / 60:.1f} min"
    )


def reproduce(
    out: str | Path,
    settings: HacksawSettings | None = None,
    workers: int | None = None,
    show_progress: bool = True,
    cluster: str | None = None,
) -> Path:
    """Run (or resume) the sweep and write Fig. 8 and the summary into ``out``.

    Args:
        out: output directory.
        settings: the sweep (default: ``HacksawSettings()``, oracle reward).
        workers: parallel processes, >= 1 (default: the number of CPUs).
        show_progress: draw rich progress bars.
        cluster: None: a pool of worker processes; ``"local"`` or an address: the runs as Ray
            tasks (:func:`latr.experiments.sweep.run_all`), the same results and layout.

    Raises:
        ValueError: bad ``workers``; missing classifier weights (reward ``classifier``);
            ``out`` cannot be written, or holds another sweep or a corrupt ``settings.json``.
            Nothing is written then.
    """
    settings = settings or HacksawSettings()
    out = Path(out)
    workers = sweep.check_workers(workers)
    check_writable_dir(out)
    wanted = {
        "experiment": EXPERIMENT,
        **settings.to_dict(),
        "classifier": classifier_provenance(settings.env),
        "warmup_actions": sweep.WARMUP_ACTIONS,
    }
    sweep.claim_and_run(
        out,
        wanted,
        "a sweep with other settings or other classifier weights",
        settings.runs(),
        _run_worker,
        (settings,),
        settings.episodes,
        workers,
        show_progress,
        _finished_line,
        cluster,
    )
    if settings.baseline_strokes > 0 and not (out / "baseline.json").exists():
        base = fdef_baseline(settings)
        if base is not None:
            write_text_atomic(out / "baseline.json", json.dumps(base, indent=2))
    write_results(out, settings)
    return out


def fdef_baseline(settings: HacksawSettings) -> dict[str, Any] | None:
    """``settings.baseline_strokes`` strokes on ``F_def`` alone: the reward and cut before learning.

    Each frame takes the action that keeps both targets (a change of 0 N), so the robot
    presses the offline plan's ``F_def``; the environment is ``settings.env`` (its judge, its
    synthesiser randomised per stroke), seeds ``BASELINE_SEED + i``.

    Returns:
        Means and standard deviations over the strokes (reward, the oracle's good frames, cut
        depth [mm]) and the falls; None when the actions have no 0 N change.
    """
    from latr.envs.tools.hacksaw import HacksawEnv

    steps = list(settings.env.action_steps)
    if 0.0 not in steps:
        return None
    keep = steps.index(0.0) * (len(steps) + 1)  # (0, 0): right * len + left
    env = HacksawEnv(settings.env)
    reward, good, depth, falls = [], [], [], 0
    for i in range(settings.baseline_strokes):
        env.reset(seed=BASELINE_SEED + i)
        info: dict[str, Any] = {}
        done = False
        while not done:
            _, _, terminated, truncated, info = env.step(keep)
            done = terminated or truncated
        stroke = info["stroke"]
        reward.append(stroke["reward"])
        good.append(stroke["oracle_reward"])
        depth.append(1e3 * stroke["depth_gain"])
        falls += int(stroke["fell"])
    return {
        "what": "F_def alone: the action keeping both targets every frame (no learning)",
        "strokes": settings.baseline_strokes,
        "first_seed": BASELINE_SEED,
        "judge": settings.env.reward,
        "reward_mean": float(np.mean(reward)),
        "reward_sd": float(np.std(reward)),
        "good_frames_mean": float(np.mean(good)),
        "depth_mm_mean": float(np.mean(depth)),
        "depth_mm_sd": float(np.std(depth)),
        "falls": falls,
    }


def read_baseline(out: Path) -> dict[str, Any] | None:
    """``out/baseline.json`` (see :func:`fdef_baseline`), or None where there is none."""
    file = out / "baseline.json"
    return read_json_object(file) if file.exists() else None


# ---- results -----------------------------------------------------------------------------
Sweep = dict[str, list[tuple[int, dict[str, np.ndarray]]]]
"""Per algorithm, ``(seed, episode columns)`` of each finished run."""


def load_sweep(out: Path, settings: HacksawSettings) -> Sweep:
    """The finished runs of the sweep in ``out``."""
    return sweep.finished_runs(settings.runs(), out)


def write_results(out: Path, settings: HacksawSettings) -> int:
    """Write ``fig8.png``, ``summary.csv`` and ``summary.md`` from the finished runs in ``out``.

    Returns:
        The number of finished runs (nothing is written when there is none).
    """
    runs = load_sweep(out, settings)
    if not runs:
        return 0
    rows = summary_rows(runs, settings)
    base = read_baseline(out)
    write_rows_csv(out / "summary.csv", rows)
    write_text_atomic(out / "summary.md", summary_markdown(rows, settings, base))
    plot_fig8(runs, settings, out / "fig8.png", base)
    return sum(len(r) for r in runs.values())


def _mean(x: np.ndarray) -> float:
    x = np.asarray(x, dtype=float)
    x = x[~np.isnan(x)]
    return round(float(x.mean()), 4) if len(x) else math.nan


def _last(x: np.ndarray) -> float:
    x = np.asarray(x, dtype=float)
    x = x[~np.isnan(x)]
    return round(float(x[-1]), 4) if len(x) else math.nan


def summary_rows(runs: Sweep, settings: HacksawSettings) -> list[dict[str, Any]]:
    """One row per finished run (the columns of ``summary.csv``).

    ``reward_*`` are frames judged expert-like per stroke (of 80), ``depth_*_mm`` the cut per
    stroke [mm], ``good_frames_*`` the oracle's good frames per stroke; ``early`` = episodes
    1 .. ``early_episodes``, ``late`` = the last ``late_episodes``; ``demo_accuracy`` is the
    estimator's agreement with the teacher's hidden actions at the run's end (LATR only);
    ``teaching_reward`` the mean reward of the stored teachings (LATR only);
    ``reward_depth_corr`` the Pearson correlation over the run's episodes between the reward and
    the cut depth (does a higher reward mean a deeper cut?).
    """
    rows = []
    for algo, algo_runs in runs.items():
        for seed, r in algo_runs:
            n = len(r["episode"])
            early = slice(0, min(settings.early_episodes, n))
            late = slice(max(0, n - settings.late_episodes), n)
            requested = np.nansum(r["requested"]) if algo == "latr" else 0.0
            taught = np.nansum(r["taught"]) if algo == "latr" else 0.0
            depth = r.get("depth_gain", np.full(n, np.nan)) * 1e3
            good = r.get("stroke.oracle_reward", np.full(n, np.nan))
            fell = r.get("stroke.fell", np.full(n, np.nan))
            rows.append(
                {
                    "algorithm": algo,
                    "seed": seed,
                    "episodes": n,
                    "requests": int(requested),
                    "taught": int(taught),
                    "failed_teachings": int(requested - taught),
                    "reward_early": _mean(r["reward"][early]),
                    "reward_late": _mean(r["reward"][late]),
                    "depth_early_mm": _mean(depth[early]),
                    "depth_late_mm": _mean(depth[late]),
                    "good_frames_early": _mean(good[early]),
                    "good_frames_late": _mean(good[late]),
                    "success_rate": _mean(r["success"]),
                    "success_late": _mean(r["success"][late]),
                    "falls": int(np.nansum(fell)),
                    "reward_depth_corr": _corr(r["reward"], depth),
                    "demo_accuracy": _last(r["demo_accuracy"]) if algo == "latr" else "",
                    "teaching_reward": (
                        _mean(r.get("demo_return", np.full(n, np.nan))) if algo == "latr" else ""
                    ),
                    "s_per_episode": round(float(r["wall_time"][-1]) / n, 3),
                }
            )
    return rows


SUMMARY_COLUMNS = (
    ("requests", "requests"),
    ("failed_teachings", "failed teachings"),
    ("reward_early", "reward, early"),
    ("reward_late", "reward, late"),
    ("good_frames_early", "cut well (oracle), early"),
    ("good_frames_late", "cut well (oracle), late"),
    ("depth_early_mm", "cut [mm], early"),
    ("depth_late_mm", "cut [mm], late"),
    ("reward_depth_corr", "r(reward, cut)"),
    ("teaching_reward", "reward of the teachings"),
    ("success_rate", "success"),
    ("s_per_episode", "s / episode"),
)
"""Columns of ``summary.md``: mean +- sd over the runs of each algorithm."""


def _corr(a: np.ndarray, b: np.ndarray) -> float:
    ok = ~(np.isnan(a) | np.isnan(b))
    if ok.sum() < 3 or np.std(a[ok]) == 0 or np.std(b[ok]) == 0:
        return float("nan")
    return round(float(np.corrcoef(a[ok], b[ok])[0, 1]), 4)


def summary_markdown(
    rows: Sequence[dict[str, Any]],
    settings: HacksawSettings,
    baseline: dict[str, Any] | None = None,
) -> str:
    """The per-algorithm means of ``summary.csv`` as Markdown, the paper's requests beside.

    With ``baseline`` (:func:`fdef_baseline`), a last paragraph gives the strokes on ``F_def``
    alone.
    """
    paper = settings.episodes == PAPER_EPISODES
    lines = [
        "# Hacksaw (paper IV-B): LATR and DQN",
        "",
        f"{settings.seeds} seeds x {settings.episodes} episodes planned per algorithm; `runs` is "
        f"how many have finished. Reward: frames judged expert-like per stroke (of "
        f"{settings.env.n_frames}, judge: {settings.env.reward}); early = episodes "
        f"1-{settings.early_episodes}, late = the last {settings.late_episodes}; mean +- sd over "
        "runs. Cut well (oracle): the frames the cutting model itself judges good, whichever "
        "judge gives the reward; r(reward, cut): the correlation of reward and cut depth over "
        "a run's episodes. "
        + (
            f"Paper: LATR asked for teaching {PAPER_REQUESTS:g} times on average."
            if paper
            else f"The paper's {PAPER_REQUESTS:g} requests are over {PAPER_EPISODES} episodes."
        ),
        "",
        *markdown_table(["algorithm", "runs", *(t for _, t in SUMMARY_COLUMNS)], []),
    ]
    for cells in mean_sd_rows(rows, [key for key, _ in SUMMARY_COLUMNS]):
        lines.append(markdown_row(cells))
    if baseline is not None:
        lines += [
            "",
            f"Before learning, {baseline['strokes']} strokes on F_def alone (the action keeping "
            f"both targets every frame, environment seeds {baseline['first_seed']}-"
            f"{baseline['first_seed'] + baseline['strokes'] - 1}): reward "
            f"{baseline['reward_mean']:.3g} +- {baseline['reward_sd']:.2g}, cut well (oracle) "
            f"{baseline['good_frames_mean']:.3g}, cut {baseline['depth_mm_mean']:.3f} +- "
            f"{baseline['depth_mm_sd']:.3f} mm, {baseline['falls']} falls (`baseline.json`).",
        ]
    return "\n".join(lines) + "\n"


def plot_fig8(
    runs: Sweep, settings: HacksawSettings, path: Path, baseline: dict[str, Any] | None = None
) -> None:
    """Fig. 8: the reward's moving average over ``smooth`` episodes, mean +- 1 sigma over runs.

    A second panel shows the cut depth per stroke the same way (the paper's figure has the
    reward only). With ``baseline`` a dashed line marks each on ``F_def`` alone.
    """
    smooth = settings.smooth
    fig, (ax, ax2) = subplots(1, 2, figsize=(12, 4.5), gridspec_kw={"width_ratios": [3, 2]})
    for algo in ALGOS:
        if algo not in runs:
            continue
        cols = [r for _, r in runs[algo]]
        name = "LATR" if algo == "latr" else "DQN"
        label = f"{name}, {len(cols)} runs"
        if algo == "latr":
            requests = np.mean([np.nansum(r["requested"]) for r in cols])
            label += f", {requests:.1f} requests"
        line = plot_reward_band(ax, cols, smooth, label)
        if all("depth_gain" in r for r in cols):
            color = line.get_color()
            plot_reward_band(ax2, cols, smooth, name, column="depth_gain", scale=1e3, color=color)
    if baseline is not None:
        ax.axhline(
            baseline["reward_mean"], color="gray", ls="--", lw=1, label="F_def alone (no learning)"
        )
        ax2.axhline(baseline["depth_mm_mean"], color="gray", ls="--", lw=1, label="F_def alone")
    paper = f" (paper: {PAPER_REQUESTS:g} requests)" if settings.episodes == PAPER_EPISODES else ""
    ax.set(
        xlabel="episode",
        ylabel=f"reward (moving average over {smooth} episodes)",
        ylim=(0, settings.env.n_frames),
        title=f"Hacksaw: reward while learning, mean ± 1σ over runs{paper}",
    )
    ax.title.set_fontsize(10)
    ax.legend(loc="upper left", fontsize=8)
    ax.grid(alpha=0.3)
    ax2.set(
        xlabel="episode",
        ylabel=f"cut per stroke [mm] (moving average over {smooth})",
        title="Depth of cut per stroke",
    )
    ax2.title.set_fontsize(10)
    ax2.grid(alpha=0.3)
    if ax2.lines:
        ax2.legend(loc="lower right", fontsize=8)
    fig.tight_layout()
    save_figure(fig, path)


def results_settings(path: str | Path) -> HacksawSettings:
    """The settings :func:`write_results` needs, read from a sweep's ``settings.json``.

    Only the sweep's shape is read (episodes, seeds, first seed, DQN included, the early and
    late phases, the smoothing, the frames per stroke and the judge); the other settings keep
    their defaults.

    Raises:
        ValueError: the file is not a hacksaw sweep's settings.
    """
    file = Path(path) / "settings.json"
    d = read_json_object(file)
    try:
        env = d["env"]
        return HacksawSettings(
            episodes=d["episodes"],
            seeds=d["seeds"],
            first_seed=d["first_seed"],
            include_dqn=bool(d["include_dqn"]),
            early_episodes=d["early_episodes"],
            late_episodes=d["late_episodes"],
            smooth=d["smooth"],
            env=replace(HacksawConfig(), n_frames=env["n_frames"], reward=env["reward"]),
        )
    except (KeyError, TypeError, ValueError) as err:
        raise ValueError(f"{file} is not a hacksaw sweep's settings ({err})") from err


__all__ = [
    "ALGOS",
    "INFO_KEYS",
    "PAPER_REQUESTS",
    "HacksawSettings",
    "classifier_provenance",
    "reproduce",
    "results_settings",
    "summary_rows",
    "write_results",
]
