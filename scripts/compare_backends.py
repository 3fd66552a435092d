"""Two pendulum sweeps of the same settings side by side, e.g. the SB3 and the fast backend.

    python scripts/compare_backends.py SWEEP_A SWEEP_B [--windows 3]

Per algorithm: each run's success rate (all episodes and per window of episodes), its teaching
requests and its mean episode length, as mean +- sd over the runs of each sweep, with the
two-sided Mann-Whitney U test's p-value of "both sweeps' runs come from one distribution".
The sweeps must hold the same settings (``settings.json``, less ``backend``).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np
from scipy import stats

from latr.experiments.pendulum_results import load_settings
from latr.experiments.runner import read_episodes


def _runs(sweep: Path, algo: str) -> list[dict[str, np.ndarray]]:
    return [read_episodes(d) for d in sorted((sweep / "runs" / algo).glob("seed*"))]


def _measures(runs: list[dict[str, np.ndarray]], windows: int) -> dict[str, list[float]]:
    out: dict[str, list[float]] = {"success": [], "requests": [], "length": []}
    for r in runs:
        n = len(r["episode"])
        out["success"].append(float(np.nanmean(r["success"])))
        out["requests"].append(float(np.nansum(r["requested"])))
        out["length"].append(float(np.mean(r["length"])))
        for part in np.array_split(np.arange(n), windows):
            key = f"success {part[0] + 1}-{part[-1] + 1}"
            out.setdefault(key, []).append(float(np.nanmean(r["success"][part])))
    return out


def main() -> None:
    """Print the comparison as a Markdown table."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("a", type=Path)
    p.add_argument("b", type=Path)
    p.add_argument("--windows", type=int, default=3)
    args = p.parse_args()
    sa, sb = (json.loads((s / "settings.json").read_text()) for s in (args.a, args.b))
    for s in (sa, sb):
        s.pop("backend", None)
    if sa != sb:
        raise SystemExit("the sweeps' settings differ (backend aside)")
    settings = load_settings(args.a)
    print(f"| algorithm | measure | {args.a.name} | {args.b.name} | Mann-Whitney p |")
    print("|---|---|---|---|---|")
    for algo in dict.fromkeys(k.algo for k in settings.runs()):
        ma = _measures(_runs(args.a, algo), args.windows)
        mb = _measures(_runs(args.b, algo), args.windows)
        for key in ma:
            x, y = np.array(ma[key]), np.array(mb[key])
            p_value = stats.mannwhitneyu(x, y).pvalue if np.ptp(np.r_[x, y]) > 0 else 1.0
            print(
                f"| {algo} ({len(x)} / {len(y)} runs) | {key} | {x.mean():.3f} +- {x.std():.3f} "
                f"| {y.mean():.3f} +- {y.std():.3f} | {p_value:.2f} |"
            )


if __name__ == "__main__":
    main()
