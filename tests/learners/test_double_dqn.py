"""Double DQN over SB3: its target, LATR over it, and the settings that choose it."""

import gymnasium as gym
import torch

import latr.learners.double_dqn as double_dqn
from conftest import balance, small_dqn_kwargs
from latr.core.loop import LATRConfig
from latr.envs import ENV_ID
from latr.experiments.runner import DQNSettings, TrainSpec, build_model
from latr.learners.double_dqn import DoubleDQN
from latr.learners.sb3 import latr_class, learn_episodes
from latr.teachers.policy import PolicyTeacher


def test_the_target_lets_the_online_network_choose_and_the_target_network_value(monkeypatch):
    model = DoubleDQN("MlpPolicy", gym.make(ENV_ID), **small_dqn_kwargs(target_update_interval=30))
    model.learn(300)  # a filled buffer, and a target network some copies behind
    batches, checked = [], []
    sample = model.replay_buffer.sample
    monkeypatch.setattr(
        model.replay_buffer,
        "sample",
        lambda n, env=None: batches.append(sample(n, env)) or batches[-1],
    )
    real_loss = double_dqn.functional.smooth_l1_loss

    def loss(q, backup):
        b = batches[-1]
        with torch.no_grad():
            online, target = (
                model.q_net(b.next_observations),
                model.q_net_target(b.next_observations),
            )
        chosen = target.gather(1, online.argmax(dim=1, keepdim=True))
        torch.testing.assert_close(backup, b.rewards + (1 - b.dones) * model.gamma * chosen)
        checked.append(not torch.equal(chosen, target.max(dim=1, keepdim=True).values))
        return real_loss(q, backup)

    monkeypatch.setattr(double_dqn.functional, "smooth_l1_loss", loss)
    model.train(gradient_steps=5, batch_size=64)
    assert len(checked) == 5 and any(checked)  # and it is not DQN's max where they disagree


def test_latr_extends_it_and_the_settings_choose_it():
    cls = latr_class(DoubleDQN)
    assert issubclass(cls, DoubleDQN)
    teacher = PolicyTeacher(balance, ENV_ID, seed=0, success_only=False)
    config = LATRConfig(window=1, interval=2, improve_threshold=float("inf"), n_demo_ini=2)
    model = cls(
        "MlpPolicy", gym.make(ENV_ID), latr_config=config, teacher=teacher, **small_dqn_kwargs()
    )
    learn_episodes(model, 6)
    assert model.latr.n_taught >= 1 and model.latr.demo_updates > 0
    spec = TrainSpec(
        env_id=ENV_ID, algorithm="dqn", latr=None, seed=0, episodes=1, dqn=DQNSettings(double=True)
    )
    assert type(build_model(spec, gym.make(ENV_ID), None)) is DoubleDQN
    spec = TrainSpec(
        env_id=ENV_ID, algorithm="dqn", latr=None, seed=0, episodes=1, dqn=DQNSettings()
    )
    assert type(build_model(spec, gym.make(ENV_ID), None)).__name__ == "DQN"
