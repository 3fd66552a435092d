"""The value a saved kanna agent gives a pull's first state, beside what its greedy pull returns.

Usage: ``python scripts/kanna_agent_values.py MODEL_ZIP [--observe-plan]``: loads the model
(``runs/<algo>/seed<N>/agent/model.zip`` of ``latr reproduce kanna``, or a shipped skill), plays
one greedy pull on the reproduction's environment (seed 0) and prints ``max_a Q(s, a)`` at its
first, middle and last state and after its last frame, the verdict, and the discounted return
from the first state (``gamma^(frames - 1) * verdict``), quoted in
``docs/results/kanna/README.md``.
"""

import sys
from dataclasses import replace

import gymnasium as gym
import numpy as np
import torch

from latr.experiments.kanna_reproduction import ENV_ID, KannaSettings
from latr.learners.sb3 import load_model_file


def main() -> None:
    """Play the pull and print the values."""
    settings = KannaSettings()
    config = replace(settings.env, observe_plan="--observe-plan" in sys.argv[2:])
    env = gym.make(ENV_ID, config=config)
    model = load_model_file(sys.argv[1], env=env, device="cpu")

    def value(obs: np.ndarray) -> float:
        with torch.no_grad():
            q = model.q_net(torch.as_tensor(obs[None], dtype=torch.float32))  # type: ignore[attr-defined]
        return float(q.max())

    obs, _ = env.reset(seed=0)
    values, done, reward, frames = [], False, 0.0, 0
    while not done:
        values.append(value(obs))
        action, _ = model.predict(obs, deterministic=True)
        obs, r, terminated, truncated, _ = env.step(int(action))
        reward = float(r)
        done, frames = terminated or truncated, frames + 1
    gamma = settings.dqn.gamma
    print(
        f"max Q: first {values[0]:.2f}, middle {values[len(values) // 2]:.2f}, last "
        f"{values[-1]:.2f}, after the last frame {value(obs):.2f}; verdict {reward:+.0f}, "
        f"return from the first state {gamma ** (frames - 1) * float(reward):+.2f}"
    )


if __name__ == "__main__":
    main()
