"""Cost of a hacksaw learning frame, part by part, beside the paper's 20 ms (``latr robot bench``).

The paper's robot learns at 50 Hz: every 20 ms frame the controller and the robot run, the
microphone's sound is judged, and the learner picks an action and updates (Algorithm 1). Here
each part is timed on :class:`~latr.envs.tools.hacksaw.HacksawEnv` with random actions:

- **physics + controller**: the frame's controller ticks and ``mj_step`` calls;
- **cutting model**: the saw's tick callback (:mod:`latr.robot.processes.saw`);
- **sound synthesis**: the frame's audio (:mod:`latr.sound.synth`);
- **spectrogram window**: the frame's causal log-mel image;
- **judge**: the oracle's verdict, plus the NIN classifier with ``reward="classifier"``;
- **action choice**: the Q-network's greedy action for one state (``model.predict``);
- **DQN update**: one gradient step on a replay minibatch (Algorithm 1 line 14, every frame);
- **demonstration updates**: ``N_demo_ini`` more gradient steps a frame right after a teaching
  (Algorithm 3), as many times the DQN update's cost.

The learner is the reproduction's
(:class:`~latr.experiments.hacksaw_reproduction.HacksawSettings`: the 150-150 tanh DQN, batch
32); its replay buffer holds the benchmark's own frames. The goal of the simulation (physics,
cutting, sound and reward together, no learner) is 10x real time: at most 2 ms of the 20 ms
frame.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import replace
from typing import NamedTuple

import numpy as np
import torch

from latr.envs.tools.hacksaw import HacksawConfig, HacksawEnv

FRAME_BUDGET_MS = 20.0
"""The paper's learning frame (50 Hz)."""
SIM_GOAL_MS = 2.0
"""Goal for simulation, sound and reward per frame: 10x faster than real time."""
SIM_PARTS = ("physics_control", "cutting", "synthesis", "window", "judge")
"""The environment's parts, in :meth:`HacksawEnv.frame_costs` names."""


class HacksawBench(NamedTuple):
    """Timings of :func:`bench_hacksaw`, mean milliseconds per learning frame.

    Attributes:
        frames: frames timed (after ``warmup``).
        reward: the judge timed (``oracle`` or ``classifier``).
        parts: ``{name: ms}`` for :data:`SIM_PARTS`.
        sim_ms: their sum (simulation, sound and reward).
        predict_ms: the learner's action choice for one state.
        update_ms: one DQN gradient step (batch ``batch_size``).
        demo_updates: ``N_demo_ini`` (demonstration updates a frame after a teaching).
        batch_size: the minibatch of an update.
        threads: PyTorch threads.
    """

    frames: int
    reward: str
    parts: dict[str, float]
    sim_ms: float
    predict_ms: float
    update_ms: float
    demo_updates: float
    batch_size: int
    threads: int

    @property
    def learn_ms(self) -> float:
        """A frame without a teaching: simulation, action choice and one update."""
        return self.sim_ms + self.predict_ms + self.update_ms

    @property
    def taught_ms(self) -> float:
        """A frame right after a teaching: plus ``N_demo_ini`` demonstration updates."""
        return self.learn_ms + self.demo_updates * self.update_ms

    @property
    def real_time_factor(self) -> float:
        """Robot time over wall time of the simulation alone."""
        return FRAME_BUDGET_MS / self.sim_ms if self.sim_ms > 0 else float("inf")


def bench_hacksaw(
    frames: int = 400,
    reward: str = "oracle",
    classifier_path: str | None = None,
    seed: int = 0,
    warmup: int = 20,
    updates: int = 200,
    threads: int = 1,
    progress: Callable[[int, int], None] | None = None,
) -> HacksawBench:
    """Time the parts of a hacksaw learning frame (module docstring).

    Args:
        frames: frames to time, random actions, episodes of 80 frames from uncut wood.
        reward: ``oracle`` or ``classifier`` (the package's weights, or ``classifier_path``).
        classifier_path: weights of the classifier (None: the package's).
        seed: actions and environment.
        warmup: frames played before timing (caches, first allocations).
        updates: gradient steps and action choices timed.
        threads: PyTorch threads while timing (restored afterwards).
        progress: called with (frames done, frames in all).

    Raises:
        HacksawError: a bad reward name, missing or damaged classifier weights (from the
            environment, with how to get them).
        ValueError: frames, warmup or updates out of range.
    """
    from stable_baselines3.common.logger import configure

    from latr.experiments.hacksaw_reproduction import HacksawSettings
    from latr.experiments.runner import TrainSpec, build_model

    if frames < 1 or warmup < 0 or updates < 1:
        raise ValueError(
            f"frames >= 1, warmup >= 0, updates >= 1; got {frames}, {warmup}, {updates}"
        )
    settings = HacksawSettings()
    config = replace(HacksawConfig(), reward=reward, classifier_path=classifier_path)
    old_threads = torch.get_num_threads()
    torch.set_num_threads(threads)
    try:
        env = HacksawEnv(config)
        spec = TrainSpec("latr/Hacksaw-v0", "dqn", None, seed, 1, settings.dqn)
        model = build_model(spec, env, None)
        model.set_logger(configure(None, []))
        buffer = model.replay_buffer
        assert buffer is not None  # made by the off-policy algorithm's setup
        rng = np.random.default_rng(seed)
        obs, _ = env.reset(seed=seed)
        total = warmup + frames
        for k in range(total):
            if k == warmup:
                env.reset_frame_costs()
            action = int(rng.integers(env.config.n_actions))
            nxt, r, term, trunc, info = env.step(action)
            buffer.add(
                obs[None], nxt[None], np.array([action]), np.array([r]), np.array([term]), [info]
            )
            obs = nxt
            if term or trunc:
                obs, _ = env.reset(seed=int(rng.integers(2**31)))
            if progress is not None:
                progress(k + 1, total)
        costs = env.frame_costs()
        parts = {p: costs[f"{p}_ms"] for p in SIM_PARTS}
        batch = settings.dqn.batch_size
        model.train(gradient_steps=5, batch_size=batch)  # warm-up
        t0 = time.perf_counter()
        model.train(gradient_steps=updates, batch_size=batch)
        update_ms = 1e3 * (time.perf_counter() - t0) / updates
        t0 = time.perf_counter()
        for _ in range(updates):
            model.predict(obs, deterministic=True)
        predict_ms = 1e3 * (time.perf_counter() - t0) / updates
    finally:
        torch.set_num_threads(old_threads)
    return HacksawBench(
        frames,
        reward,
        parts,
        float(sum(parts.values())),
        predict_ms,
        update_ms,
        float(settings.n_demo_ini),
        batch,
        threads,
    )


LABELS = {
    "physics_control": "physics + controller",
    "cutting": "cutting model",
    "synthesis": "sound synthesis",
    "window": "spectrogram window",
    "judge": "judge",
}
"""Row names of the parts."""


def bench_rows(res: HacksawBench) -> list[tuple[str, float, str]]:
    """``(quantity, ms per frame, remark)`` rows of the benchmark's table."""
    judge = "oracle verdict" if res.reward == "oracle" else "oracle verdict + NIN classifier"
    rows = [(LABELS[p], res.parts[p], judge if p == "judge" else "") for p in SIM_PARTS]
    rows += [
        (
            "simulation, sound and reward",
            res.sim_ms,
            f"goal <= {SIM_GOAL_MS:g} ms; {res.real_time_factor:.1f}x real time",
        ),
        ("action choice", res.predict_ms, "Q-network, one state"),
        ("DQN update", res.update_ms, f"one gradient step, batch {res.batch_size}"),
        ("frame while learning", res.learn_ms, f"of the paper's {FRAME_BUDGET_MS:g} ms"),
        (
            "frame after a teaching",
            res.taught_ms,
            f"+ {res.demo_updates:g} demonstration updates (N_demo_ini)",
        ),
    ]
    return rows


__all__ = [
    "FRAME_BUDGET_MS",
    "SIM_GOAL_MS",
    "HacksawBench",
    "bench_hacksaw",
    "bench_rows",
]
