"""``latr bench --sweep``: update throughput of the fast backend beside SB3 and raw PyTorch.

A sweep's cost is its gradient updates (paper IV-A: a 150-150 tanh Q-network, minibatches of
32). Three ways to make them are measured in this process, one after another, each on a replay
buffer of ``replay`` random transitions of the pendulum's shape:

- **SB3**: ``DQN.train`` of Stable-Baselines3 (what the SB3 backend runs per frame);
- **raw PyTorch**: the same update written directly for one run (``nn.Sequential``, Adam,
  Huber loss, gradient clipping), no framework around it;
- **fast backend**: :class:`latr.learners.fast.FastDQN`, R runs updated together.

Each reports *seed-updates per second*: updates of one run's network per second of wall time
(R of them per call for the fast backend), replay sampling included.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import NamedTuple

import gymnasium as gym
import numpy as np
import torch

ENV_ID = "latr/SparseCartPole-v0"


@dataclass(frozen=True)
class SweepBenchConfig:
    """What ``latr bench --sweep`` measures.

    Attributes:
        updates: timed updates per variant (per run for the fast backend).
        replay: transitions in each replay buffer.
        runs: R of the fast backend's batches.
        threads: torch threads.
        seed: seed of every variant.
    """

    updates: int = 1000
    replay: int = 5000
    runs: tuple[int, ...] = (10, 20, 40)
    threads: int = 1
    seed: int = 0


class ThroughputRow(NamedTuple):
    """One variant's throughput."""

    name: str
    runs: int
    seconds: float
    seed_updates_per_s: float


def _sb3(cfg: SweepBenchConfig) -> ThroughputRow:
    from stable_baselines3 import DQN

    from latr.experiments.runner import DQNSettings

    env = gym.make(ENV_ID)
    model = DQN("MlpPolicy", env, **DQNSettings(learning_starts=0).sb3_kwargs(cfg.seed))
    model._setup_learn(total_timesteps=cfg.replay)
    rng = np.random.default_rng(cfg.seed)
    rb = model.replay_buffer
    assert rb is not None
    for _ in range(cfg.replay):
        o, o2 = rng.standard_normal((2, 1, 4)).astype(np.float32)
        rb.add(o, o2, rng.integers(0, 2, (1, 1)), np.zeros(1), np.zeros(1), [{}])
    model.train(gradient_steps=20, batch_size=32)  # warm-up
    t0 = time.perf_counter()
    model.train(gradient_steps=cfg.updates, batch_size=32)
    s = time.perf_counter() - t0
    return ThroughputRow("SB3 DQN.train", 1, s, cfg.updates / s)


def _raw(cfg: SweepBenchConfig) -> ThroughputRow:
    torch.manual_seed(cfg.seed)
    rng = np.random.default_rng(cfg.seed)
    obs = rng.standard_normal((cfg.replay, 4)).astype(np.float32)
    nxt = rng.standard_normal((cfg.replay, 4)).astype(np.float32)
    act = rng.integers(0, 2, cfg.replay)
    rew = np.zeros(cfg.replay, np.float32)
    done = np.zeros(cfg.replay, np.float32)

    def net() -> torch.nn.Sequential:
        return torch.nn.Sequential(
            torch.nn.Linear(4, 150),
            torch.nn.Tanh(),
            torch.nn.Linear(150, 150),
            torch.nn.Tanh(),
            torch.nn.Linear(150, 2),
        )

    q, target = net(), net()
    target.load_state_dict(q.state_dict())
    opt = torch.optim.Adam(q.parameters(), lr=1e-3)

    def update() -> None:
        i = rng.integers(0, cfg.replay, 32)
        o, a, r = torch.as_tensor(obs[i]), torch.as_tensor(act[i]), torch.as_tensor(rew[i])
        o2, d = torch.as_tensor(nxt[i]), torch.as_tensor(done[i])
        with torch.no_grad():
            backup = r + (1 - d) * 0.95 * target(o2).max(dim=1).values
        loss = torch.nn.functional.smooth_l1_loss(q(o).gather(1, a[:, None]).squeeze(1), backup)
        opt.zero_grad()
        loss.backward()
        torch.nn.utils.clip_grad_norm_(q.parameters(), 10.0)
        opt.step()

    for _ in range(20):
        update()
    t0 = time.perf_counter()
    for _ in range(cfg.updates):
        update()
    s = time.perf_counter() - t0
    return ThroughputRow("raw PyTorch, 1 run", 1, s, cfg.updates / s)


def _fast(cfg: SweepBenchConfig, n_runs: int) -> ThroughputRow:
    import latr.envs  # noqa: F401  (registers the pendulum)
    from latr.learners.fast import DQNParams, FastDQN, RunSpec

    runs = [RunSpec(cfg.seed + i) for i in range(n_runs)]
    batch = FastDQN(lambda: gym.make(ENV_ID), runs, DQNParams(), cfg.replay)
    rng = np.random.default_rng(cfg.seed)
    batch.obs_buf[:] = rng.standard_normal(batch.obs_buf.shape)
    batch.next_obs_buf[:] = rng.standard_normal(batch.obs_buf.shape)
    batch.act_buf[:] = rng.integers(0, 2, batch.act_buf.shape)
    batch.replay_size[:] = cfg.replay
    every = np.arange(n_runs)
    for _ in range(20):
        batch._update(every, batch._replay_batch(every))
    t0 = time.perf_counter()
    for _ in range(cfg.updates):
        batch._update(every, batch._replay_batch(every))
    s = time.perf_counter() - t0
    return ThroughputRow(f"fast backend, R = {n_runs}", n_runs, s, n_runs * cfg.updates / s)


def run_sweep_bench(cfg: SweepBenchConfig | None = None) -> list[ThroughputRow]:
    """SB3, raw PyTorch, then the fast backend at each R, in this process."""
    cfg = cfg or SweepBenchConfig()
    old = torch.get_num_threads()
    torch.set_num_threads(cfg.threads)
    try:
        rows = [_sb3(cfg), _raw(cfg)]
        rows += [_fast(cfg, r) for r in cfg.runs]
    finally:
        torch.set_num_threads(old)
    return rows


def format_sweep_bench(rows: list[ThroughputRow]) -> str:
    """The table, with each variant's ratio to SB3 and to raw PyTorch, and the closing line."""
    sb3, raw = rows[0].seed_updates_per_s, rows[1].seed_updates_per_s
    lines = [
        f"{'variant':<24}{'runs':>5}{'seconds':>9}{'seed-updates/s':>16}{'x SB3':>8}{'x raw':>8}"
    ]
    for r in rows:
        lines.append(
            f"{r.name:<24}{r.runs:>5}{r.seconds:>9.2f}{r.seed_updates_per_s:>16.0f}"
            f"{r.seed_updates_per_s / sb3:>8.2f}{r.seed_updates_per_s / raw:>8.2f}"
        )
    best = max(rows[2:], key=lambda r: r.seed_updates_per_s) if len(rows) > 2 else rows[1]
    lines.append(f"raw PyTorch: {raw / sb3:.1f}x SB3")
    lines.append(f"fast backend: {best.seed_updates_per_s / sb3:.1f}x SB3 (R = {best.runs})")
    return "\n".join(lines)


__all__ = ["SweepBenchConfig", "ThroughputRow", "format_sweep_bench", "run_sweep_bench"]
