"""Double DQN over Stable-Baselines3: DQN whose target lets the online network pick the action.

SB3's DQN backs up ``r + gamma (1 - done) max_a Q_target(s', a)``. With many actions and a
long horizon the max of noisy estimates is biased upwards, and the bias is bootstrapped frame
after frame (measured on the kanna: a start state's value climbed past 10 for returns within
+-1, ``docs/results/kanna/README.md``). Double DQN (van Hasselt, Guez and Silver, AAAI 2016)
backs up ``r + gamma (1 - done) Q_target(s', argmax_a Q(s', a))``: the online network chooses,
the target network values. Everything else is SB3's DQN (Huber loss, gradient clipping, the
target copies, exploration), and LATR extends it as any off-policy learner
(``latr_class(DoubleDQN)``).
"""

from __future__ import annotations

import numpy as np
import torch
from stable_baselines3 import DQN
from torch.nn import functional


class DoubleDQN(DQN):
    """SB3's DQN with Double DQN's target (module docstring)."""

    def train(self, gradient_steps: int, batch_size: int = 100) -> None:
        """``gradient_steps`` updates of the Q-network on replay minibatches."""
        self.policy.set_training_mode(True)
        self._update_learning_rate(self.policy.optimizer)
        losses = []
        for _ in range(gradient_steps):
            batch = self.replay_buffer.sample(batch_size, env=self._vec_normalize_env)  # type: ignore[union-attr]
            with torch.no_grad():
                chosen = self.q_net(batch.next_observations).argmax(dim=1, keepdim=True)
                next_q = self.q_net_target(batch.next_observations).gather(1, chosen)
                # n-step replay (SB3's NStepReplayBuffer) gives each row its gamma^k
                gamma = self.gamma if batch.discounts is None else batch.discounts
                backup = batch.rewards + (1 - batch.dones) * gamma * next_q
            q = self.q_net(batch.observations).gather(1, batch.actions.long())
            loss = functional.smooth_l1_loss(q, backup)
            losses.append(loss.item())
            self.policy.optimizer.zero_grad()
            loss.backward()
            torch.nn.utils.clip_grad_norm_(self.policy.parameters(), self.max_grad_norm)
            self.policy.optimizer.step()
        self._n_updates += gradient_steps
        self.logger.record("train/n_updates", self._n_updates, exclude="tensorboard")
        self.logger.record("train/loss", float(np.mean(losses)))


__all__ = ["DoubleDQN"]
