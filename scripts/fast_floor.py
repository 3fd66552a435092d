"""How fast the full pendulum reproduction could be on this machine: the floor of its parts.

Usage: ``python scripts/fast_floor.py [SWEEP_DIR]`` (default ``docs/results/pendulum/fast``, the
committed fast-backend sweep, whose runs' ``summary.json`` give the work: gradient updates,
frames, and one estimator fit per LATR episode). On one torch thread it times

- **update, all runs moving**: the fast backend's update (``FastDQN._update``, as ``latr bench
  --sweep`` times it) on ``R`` runs at once (the pendulum's 150-150 tanh network, batch 32):
  what one update costs when every run of a batch moves;
- **kernels only**: the same products and activations into preallocated tensors (``out=``),
  no gradient clipping, no Adam, no Python between them: the arithmetic's floor;
- **estimator fit**: one :meth:`latr.core.estimator.ActionEstimator.fit` (50 minibatches) on
  a replay of 30 000 pendulum frames, as LATR makes at every episode end;
- **environment frame**: one frame of the pendulum (``latr.envs.ENV_ID``),

and multiplies each by the sweep's counts, over 2 cores, to print a projected wall time of
each part beside the measured one and the 15-minute goal. A projection, not a run: it assumes
perfect batching (every sub-step moves ``R`` runs) and no other cost.
"""

import itertools
import json
import sys
import time
from collections.abc import Callable
from pathlib import Path

import gymnasium as gym
import numpy as np
import torch

from latr.core.estimator import ActionEstimator, EstimatorConfig
from latr.envs import ENV_ID
from latr.learners.fast import _init_params

CORES = 2
RUNS = 20
BATCH = 32
SIZES = (4, 150, 150, 2)


def best_of(fn: Callable[[], object], repeat: int = 5, number: int = 50) -> float:
    """The fastest mean time of ``number`` calls of ``fn`` over ``repeat`` tries [s]."""
    fn()
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        for _ in range(number):
            fn()
        times.append((time.perf_counter() - t0) / number)
    return min(times)


def network(r: int) -> list[torch.Tensor]:
    """Weights ``[R, in, out]`` and biases ``[R, 1, out]`` of ``r`` runs (the backend's init)."""
    return _init_params(SIZES, range(r), torch.float32)


def update_cost(r: int) -> float:
    """Seconds per seed-update of the fast backend's update with ``r`` runs moving.

    ``FastDQN._update`` on replay minibatches, as ``latr bench --sweep`` times it.
    """
    from latr.experiments.sweep_bench import SweepBenchConfig, _fast

    row = _fast(SweepBenchConfig(updates=300), r)
    return 1.0 / row[-1]


def kernel_cost(r: int) -> float:
    """Seconds per seed-update of the update's products and activations alone."""
    w = network(r)
    x, nxt = torch.randn(r, BATCH, SIZES[0]), torch.randn(r, BATCH, SIZES[0])
    hs = [torch.empty(r, BATCH, o) for o in SIZES[1:]]
    ht = [torch.empty(r, BATCH, o) for o in SIZES[1:]]
    gw = [torch.empty(r, i, o) for i, o in itertools.pairwise(SIZES)]
    dx = [torch.empty(r, BATCH, i) for i in SIZES[1:-1]]
    n = len(SIZES) - 1

    def forward(inp: torch.Tensor, out: list[torch.Tensor]) -> None:
        h = inp
        for i in range(n):
            torch.baddbmm(w[2 * i + 1], h, w[2 * i], out=out[i])
            if i < n - 1:
                torch.tanh(out[i], out=out[i])
            h = out[i]

    def once() -> None:
        forward(nxt, ht)  # target network
        forward(x, hs)  # online network
        dz = hs[-1]
        for i in reversed(range(n)):
            torch.bmm((x if i == 0 else hs[i - 1]).transpose(1, 2), dz, out=gw[i])
            if i > 0:
                torch.bmm(dz, w[2 * i].transpose(1, 2), out=dx[i - 1])
                dz = dx[i - 1]

    return best_of(once) / r


def fit_cost() -> float:
    """Seconds per estimator fit on 30 000 pendulum frames."""
    rng = np.random.default_rng(0)
    obs = rng.standard_normal((30_000, SIZES[0])).astype(np.float32)
    nxt = obs + 0.01 * rng.standard_normal(obs.shape).astype(np.float32)
    actions = rng.integers(0, SIZES[-1], size=(30_000, 1))
    est = ActionEstimator(
        gym.spaces.Box(-np.inf, np.inf, (SIZES[0],), np.float32),
        gym.spaces.Discrete(SIZES[-1]),
        EstimatorConfig(seed=0),
    )
    return best_of(lambda: est.fit(obs, nxt, actions, rng), repeat=3, number=5)


def frame_cost() -> float:
    """Seconds per frame of the pendulum environment (random actions)."""
    env = gym.make(ENV_ID)
    env.reset(seed=0)
    rng = np.random.default_rng(0)

    def once() -> None:
        _, _, term, trunc, _ = env.step(int(rng.integers(2)))
        if term or trunc:
            env.reset()

    return best_of(once, number=500)


def main() -> None:
    """Time the parts and print the projection."""
    torch.set_num_threads(1)
    sweep = Path(sys.argv[1] if len(sys.argv) > 1 else "docs/results/pendulum/fast")
    runs = [json.loads(p.read_text()) for p in sorted(sweep.glob("runs/*/*/summary.json"))]
    if not runs:
        raise SystemExit(f"no runs/*/*/summary.json under {sweep}")
    updates = sum(r["updates"] for r in runs)
    frames = sum(r["timesteps"] for r in runs)
    fits = sum(r["episodes"] for r in runs if r.get("latr"))
    print(f"sweep {sweep}: {len(runs)} runs, {updates} updates, {frames} frames, {fits} fits")
    print(f"one torch thread, {CORES} cores, R = {RUNS} runs per update\n")
    parts = [
        ("update, all runs moving", update_cost(RUNS), updates, "per seed-update"),
        ("kernels only", kernel_cost(RUNS), updates, "per seed-update"),
        ("estimator fit", fit_cost(), fits, "per fit"),
        ("environment frame", frame_cost(), frames, "per frame"),
    ]
    print(f"{'part':26s} {'cost':>12s}  {'count':>10s}  {'min on ' + str(CORES) + ' cores':>14s}")
    for name, cost, count, unit in parts:
        minutes = cost * count / CORES / 60
        print(f"{name:26s} {cost * 1e6:9.1f} us  {count:10d}  {minutes:14.1f}   ({unit})")
    update, kernels, fit, frame = (p[1] * p[2] / CORES / 60 for p in parts)
    print(
        f"\nfloor with today's update and fits: {update + fit + frame:.1f} min; "
        f"with the kernels alone and today's fits: {kernels + fit + frame:.1f} min; goal 15 min"
    )


if __name__ == "__main__":
    main()
