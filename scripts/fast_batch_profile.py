"""Where a batch of the pendulum sweep spends its time on the fast backend.

Usage: ``python scripts/fast_batch_profile.py EPISODES SEEDS [--no-profile]``: one batch of
the sweep's runs (DQN and LATR ir = 0.5, 1, 10, ``SEEDS`` seeds each, so 4 x SEEDS runs) plays
``EPISODES`` episodes in one process, as ``latr reproduce pendulum --backend fast`` plays it.
It prints the wall time, the gradient updates made (replay and demonstration), the frames, the
updates per second and, unless ``--no-profile``, the 25 functions that took the most time of
their own (cProfile; the profiler slows the run by about a fifth). To compare two versions of
the code, run it from both checkouts at the same time (``PYTHONPATH=OTHER/src``), so that
both see the same load.
"""

import cProfile
import pstats
import sys
import tempfile
import time
from dataclasses import replace

from latr.experiments.pendulum_results import PendulumSettings
from latr.experiments.pendulum_sweep import _run_batch_worker


def main() -> None:
    """Play the batch and print its numbers."""
    episodes, seeds = int(sys.argv[1]), int(sys.argv[2])
    profile = "--no-profile" not in sys.argv[3:]
    settings = replace(PendulumSettings(), episodes=episodes, seeds=seeds)
    keys = settings.runs()
    with tempfile.TemporaryDirectory() as out:
        profiler = cProfile.Profile()
        t0 = time.perf_counter()
        if profile:
            profiler.enable()
        done = _run_batch_worker(keys, settings, out, False)
        profiler.disable()
        wall = time.perf_counter() - t0
    updates = sum(s["updates"] for _, s in done)
    frames = sum(s["timesteps"] for _, s in done)
    print(f"{len(keys)} runs x {episodes} episodes: {wall:.1f} s wall")
    print(f"updates {updates}  frames {frames}  updates/s {updates / wall:.0f}")
    print(f"teaching requests per run: {[s['requests'] for _, s in done]}")
    if profile:
        pstats.Stats(profiler).sort_stats("tottime").print_stats(25)


if __name__ == "__main__":
    main()
