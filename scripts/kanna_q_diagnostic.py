"""DQN or Double DQN on the kanna, with the Q-value of every pull's first state logged.

Usage: ``python scripts/kanna_q_diagnostic.py VARIANT OUT_DIR [SEED ...]`` (default seed 0):
the runs (``latr.learners.fast``, no teaching, the settings of ``latr reproduce kanna``: 400
pulls, gamma 0.99, Adam 1e-3, target copied every 100 frames) learn in one process. After each
pull, the network's ``max_a Q(s_0, a)`` of that pull's first state is logged beside what the
pull returned from that state (``gamma^(frames - 1) * verdict``, within +-1). Writes
``OUT_DIR/seed<N>.csv`` (episode, success, reward, q_start, return_start) and prints success and
the mean of both per 50 pulls.

VARIANT is ``dqn`` or ``double`` (Double DQN's target, ``DQNParams.double``), optionally followed
by changes joined with ``+``: ``plan`` (``KannaConfig.observe_plan``: the press targets and the
pull's phase in the state), ``lr1e-4`` (Adam's step 1e-4), ``gamma095`` (gamma 0.95),
``target1000`` (target copied every 1000 frames); e.g. ``double+plan``.
"""

import csv
import sys
from dataclasses import replace
from pathlib import Path

import gymnasium as gym
import numpy as np
import torch

from latr.core.loop import EpisodeRecord
from latr.envs import KANNA_ID
from latr.experiments.fast_sweep import dqn_params
from latr.experiments.kanna_reproduction import KannaSettings
from latr.learners.fast import FastDQN, RunSpec

CHANGES: dict[str, dict[str, float | int]] = {
    "lr1e-4": {"learning_rate": 1e-4},
    "gamma095": {"gamma": 0.95},
    "target1000": {"target_update_interval": 1000},
}


def main() -> None:
    """Train the runs and write their logs."""
    variant, out = sys.argv[1], Path(sys.argv[2])
    seeds = [int(s) for s in sys.argv[3:]] or [0]
    base, *changes = variant.split("+")
    if base not in ("dqn", "double"):
        raise SystemExit(f"unknown learner {base!r}; valid: dqn, double")
    torch.set_num_threads(1)
    s = KannaSettings()
    params = replace(dqn_params(s.dqn), double=base == "double")
    env = s.env
    for change in changes:
        if change == "plan":
            env = replace(env, observe_plan=True)
        elif change in CHANGES:
            params = replace(params, **CHANGES[change])
        else:
            raise SystemExit(f"unknown change {change!r}; valid: plan, {', '.join(CHANGES)}")
    frames = env.n_frames
    batch = FastDQN(
        lambda: gym.make(KANNA_ID, config=env),
        [RunSpec(seed) for seed in seeds],
        params,
        s.episodes * frames,
    )
    rows: list[list[dict[str, float]]] = [[] for _ in seeds]

    def seen(r: int, rec: EpisodeRecord) -> None:
        first = rec.timesteps - rec.length
        x = torch.as_tensor(batch.obs_buf[r : r + 1, first : first + 1])
        with torch.no_grad():
            q = batch.q_values([p[r : r + 1] for p in batch.params], x)[0, 0]
        rows[r].append(
            {
                "episode": rec.episode,
                "success": int(bool(rec.success)),
                "reward": rec.reward,
                "q_start": round(float(q.max()), 4),
                "return_start": round(params.gamma ** (rec.length - 1) * rec.reward, 4),
            }
        )
        if rec.episode % 50 == 0:
            last = rows[r][-50:]
            print(
                f"seed {seeds[r]} pulls {rec.episode - 49}-{rec.episode}: success "
                f"{np.mean([x['success'] for x in last]):.2f}, mean max Q(s_0) "
                f"{np.mean([x['q_start'] for x in last]):.2f}, return from s_0 "
                f"{np.mean([x['return_start'] for x in last]):.2f}",
                flush=True,
            )

    batch.learn_episodes(s.episodes, on_episode=seen)
    out.mkdir(parents=True, exist_ok=True)
    for seed, log in zip(seeds, rows, strict=True):
        with (out / f"seed{seed}.csv").open("w", newline="") as f:
            writer = csv.DictWriter(f, fieldnames=list(log[0]))
            writer.writeheader()
            writer.writerows(log)


if __name__ == "__main__":
    main()
