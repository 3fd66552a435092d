"""Which frames of hard sawing the shipped sound classifier judges expert-like, and why.

Plays 6 hard strokes (``hacksaw_data.KINDS["hard"]``, profile seeds 100-105, environment seeds
200-205) with the classifier as the judge and counts, among the frames that did not cut well by
the cutting model's verdict, those judged expert-like, per failed criterion of the oracle
(``OracleConfig``). Usage: ``python scripts/hacksaw_hard_frames.py`` (about a minute). Its
output is quoted in docs/results/hacksaw/README.md.
"""

import numpy as np

from latr.envs.tools import hacksaw_data as hd
from latr.envs.tools.hacksaw import HacksawConfig, HacksawEnv


def main() -> None:
    """Play the strokes and print the counts."""
    env = HacksawEnv(HacksawConfig(reward="classifier"))
    rows = []
    for k in range(6):
        press = hd.press_profile(hd.KINDS["hard"], np.random.default_rng(100 + k), 80, 0.02)
        env.reset(seed=200 + k)
        for target in press:
            _, _, terminated, truncated, info = env.step_target(target)
            g = info["regimes"]
            rows.append(
                (
                    info["judged"],
                    info["oracle"],
                    info["chip"] * 1e6,
                    g["binding"],
                    g["stuck"],
                    info["speed"],
                )
            )
            if terminated or truncated:
                break
    judged, good, chip, binding, stuck, speed = np.array(rows, dtype=float).T
    bad = good == 0
    wrong = (judged == 1) & bad
    print(
        f"{len(rows)} frames, {int(bad.sum())} did not cut well, {int(wrong.sum())} of those "
        "judged expert-like"
    )
    for name, cond in (
        ("chip > 20 um (too thick for the gullets)", chip > 20),
        ("binding share > 0.1", binding > 0.1),
        ("stuck share > 0.25", stuck > 0.25),
        ("blade slower than 0.02 m/s", speed < 0.02),
    ):
        print(
            f"{name:42s} {int(np.sum(bad & cond)):4d} frames, {int(np.sum(wrong & cond)):4d} "
            "judged expert-like"
        )


if __name__ == "__main__":
    main()
