"""``latr bench``: per-frame learning latency of LATR against plain SB3 DQN (paper IV-A-1).

Both backends are measured: SB3 (:mod:`latr.learners.sb3`) and the fast backend
(:mod:`latr.learners.fast`) with one run, as on the robot.

A learning frame is one pass of Algorithm 1's inner loop: act (epsilon-greedy), step the
environment, store the transition, one update from the replay buffer, then N_demo updates from
the demonstration buffer (and, at an episode's end, the estimator's fit and relabelling). The
paper sized its network "so that the learning process terminates within 20 ms (50 Hz) per frame".

Each variant runs in the same process, one after another, on the paper's network (150-150
tanh) with the replay buffer pre-filled and, for LATR, a labelled demonstration buffer holding
the shipped expert episodes; N_demo is held fixed (N_demo_ini = N, r_d = 0). Times are wall
clock per frame over ``frames`` measured frames after ``warmup`` frames.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, replace
from typing import NamedTuple

import gymnasium as gym
import numpy as np
import torch
from stable_baselines3 import DQN
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.off_policy_algorithm import OffPolicyAlgorithm

from latr.experiments.runner import DQNSettings
from latr.learners.sb3 import LATRDQN, LATRConfig

ENV_ID = "latr/SparseCartPole-v0"
BUDGET_MS = 20.0
"""The paper's per-frame budget: 50 Hz."""


class _FrameTimer(BaseCallback):
    """Time between consecutive ``on_step`` calls = one whole frame of SB3's loop."""

    def __init__(self) -> None:
        super().__init__()
        self.times: list[float] = []
        self._last: float | None = None

    def _on_step(self) -> bool:
        now = time.perf_counter()
        if self._last is not None:
            self.times.append(now - self._last)
        self._last = now
        return True


class BenchRow(NamedTuple):
    """Latency of one variant [ms per frame]."""

    name: str
    n_demo: int | None
    mean_ms: float
    p50_ms: float
    p99_ms: float
    max_ms: float
    updates_per_frame: float


@dataclass(frozen=True)
class BenchConfig:
    """What ``latr bench`` measures.

    Attributes:
        frames: measured frames per variant.
        warmup: frames before measuring (fills the replay buffer past ``learning_starts``).
        n_demos: N_demo values of the LATR variants (the issue's 0, 10, 20).
        threads: torch threads (1 = one learner per core, as the reproduction runs).
        seed: seed of every variant.
        fast: also measure the fast backend (:mod:`latr.learners.fast`, one run) at each N_demo.
    """

    frames: int = 2000
    warmup: int = 1000
    n_demos: tuple[int, ...] = (0, 10, 20)
    threads: int = 1
    seed: int = 0
    fast: bool = True


def _measure(
    model: OffPolicyAlgorithm, cfg: BenchConfig, name: str, n_demo: int | None
) -> BenchRow:
    model.learn(cfg.warmup)
    timer = _FrameTimer()
    updates0 = model._n_updates
    model.learn(cfg.frames, callback=timer, reset_num_timesteps=False)
    t = np.array(timer.times) * 1e3
    return BenchRow(
        name,
        n_demo,
        float(t.mean()),
        float(np.percentile(t, 50)),
        float(np.percentile(t, 99)),
        float(t.max()),
        (model._n_updates - updates0) / cfg.frames,
    )


def run_bench(cfg: BenchConfig | None = None) -> list[BenchRow]:
    """Measure plain SB3 DQN, then LATR at each N_demo, in this process."""
    from latr.teachers.recorded import default_pendulum_teacher

    cfg = cfg or BenchConfig()
    torch.set_num_threads(cfg.threads)
    dqn = replace(DQNSettings(), learning_starts=cfg.warmup // 2)
    rows = [
        _measure(
            DQN("MlpPolicy", gym.make(ENV_ID), **dqn.sb3_kwargs(cfg.seed)), cfg, "SB3 DQN", None
        )
    ]
    teacher = default_pendulum_teacher()
    rng = np.random.default_rng(cfg.seed)
    for n in cfg.n_demos:
        latr_cfg = LATRConfig(improve_threshold=0.0, n_demo_ini=float(n), decay_ratio=0.0)
        model = LATRDQN(
            "MlpPolicy", gym.make(ENV_ID), latr_config=latr_cfg, **dqn.sb3_kwargs(cfg.seed)
        )
        for _ in range(10):  # ten expert episodes in the demonstration buffer
            demo = teacher.demonstrate(rng)
            assert demo is not None
            model.latr.demo_buffer.add(demo)
        model.latr.demo_buffer.relabel(model.latr.estimator)
        model.latr.e_prev = 1  # as if taught: N_demo = floor(n - 0 * (e - 1)) = n
        model.latr.n_demo = latr_cfg.schedule.n_demo(1, 1)
        rows.append(_measure(model, cfg, f"LATR N_demo={n}", n))
    if cfg.fast:
        rows += [_measure_fast(cfg, n) for n in cfg.n_demos]
    return rows


def _measure_fast(cfg: BenchConfig, n: int) -> BenchRow:
    """One LATR run of the fast backend (R = 1), set up as the SB3 variants are."""
    from latr.learners.fast import DQNParams, FastDQN, RunSpec
    from latr.teachers.recorded import default_pendulum_teacher

    d = replace(DQNSettings(), learning_starts=cfg.warmup // 2)
    params = DQNParams(
        net_arch=d.net_arch,
        activation=d.activation,
        gamma=d.gamma,
        epsilon=d.epsilon,
        learning_rate=d.learning_rate,
        batch_size=d.batch_size,
        learning_starts=d.learning_starts,
        target_update_interval=d.target_update_interval,
    )
    latr_cfg = LATRConfig(improve_threshold=0.0, n_demo_ini=float(n), decay_ratio=0.0)
    horizon = cfg.warmup + cfg.frames + 1
    batch = FastDQN(
        lambda: gym.make(ENV_ID), [RunSpec(cfg.seed, latr_cfg)], params, horizon=horizon
    )
    loop = batch.loops[0]
    assert loop is not None
    teacher, rng = default_pendulum_teacher(), np.random.default_rng(cfg.seed)
    for _ in range(10):  # ten expert episodes in the demonstration buffer
        demo = teacher.demonstrate(rng)
        assert demo is not None
        loop.demo_buffer.add(demo)
    loop.demo_buffer.relabel(loop.estimator)
    loop.e_prev, loop.n_demo = 1, latr_cfg.schedule.n_demo(1, 1)
    for _ in range(cfg.warmup):
        batch.step_frames()
    updates0, times = int(batch.updates[0]), []
    for _ in range(cfg.frames):
        t0 = time.perf_counter()
        batch.step_frames()
        times.append(time.perf_counter() - t0)
    t = np.array(times) * 1e3
    return BenchRow(
        f"fast N_demo={n}",
        n,
        float(t.mean()),
        float(np.percentile(t, 50)),
        float(np.percentile(t, 99)),
        float(t.max()),
        (int(batch.updates[0]) - updates0) / cfg.frames,
    )


def format_bench(rows: list[BenchRow]) -> str:
    """The table ``latr bench`` prints, with ratios to the plain DQN row."""
    base = rows[0].mean_ms
    lines = [
        f"{'variant':<18}{'mean ms':>9}{'p50':>8}{'p99':>8}{'max':>8}{'upd/frame':>11}"
        f"{'x DQN':>8}{'in 20 ms':>10}",
    ]
    for r in rows:
        lines.append(
            f"{r.name:<18}{r.mean_ms:>9.2f}{r.p50_ms:>8.2f}{r.p99_ms:>8.2f}{r.max_ms:>8.2f}"
            f"{r.updates_per_frame:>11.1f}{r.mean_ms / base:>8.2f}"
            f"{'yes' if r.p99_ms <= BUDGET_MS else 'no':>10}"
        )
    return "\n".join(lines)
