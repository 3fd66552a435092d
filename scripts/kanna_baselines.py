"""The kanna's success ratio without learning: uniformly random actions, and F_def alone.

Usage: ``python scripts/kanna_baselines.py [EPISODES]`` (100 each by default, about two
minutes). Its output is quoted in ``docs/results/kanna/README.md`` beside Fig. 11: the first
episodes of a run act almost at random (SB3's warm-up, then epsilon-greedy over an untrained
Q-network), so the random-action ratio is where the curves start. Environment seeds 10 000 + i,
apart from the runs'.
"""

import sys
from collections.abc import Callable

import numpy as np

from latr.envs.tools.kanna import KannaConfig, KannaEnv

KEEP = 12  # action (0, 0): keep both press targets, i.e. F_def


def success_ratio(
    env: KannaEnv, episodes: int, policy: Callable[[np.random.Generator], int]
) -> tuple[float, np.ndarray]:
    """Success ratio over ``episodes`` strokes and the mean final press target per hand."""
    wins, targets = 0, []
    for i in range(episodes):
        env.reset(seed=10_000 + i)
        rng = np.random.default_rng(i)
        while True:
            _, _, terminated, truncated, info = env.step(policy(rng))
            if terminated or truncated:
                break
        wins += int(info["is_success"])
        targets.append(info["target"])
    return wins / episodes, np.mean(targets, axis=0)


def main() -> None:
    """Print both ratios."""
    n = int(sys.argv[1]) if len(sys.argv) > 1 else 100
    env = KannaEnv(KannaConfig())
    for name, policy in (
        ("random actions", lambda rng: int(rng.integers(25))),
        ("F_def alone (keep)", lambda rng: KEEP),
    ):
        ratio, target = success_ratio(env, n, policy)
        print(
            f"{name:20s}: success {ratio:.2f} over {n} strokes; final press target right "
            f"{target[0]:.1f} N, left {target[1]:.1f} N (mean)"
        )


if __name__ == "__main__":
    main()
