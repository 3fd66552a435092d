"""Double DQN over SB3: its target, LATR over it, and the settings that choose it."""

import gymnasium as gym
import pytest
import torch
from stable_baselines3.common.buffers import NStepReplayBuffer

import latr.learners.double_dqn as double_dqn
from conftest import balance, small_dqn_kwargs
from latr.core.loop import LATRConfig
from latr.envs import ENV_ID
from latr.experiments.runner import DQNSettings, TrainSpec, build_model
from latr.learners.double_dqn import DoubleDQN
from latr.learners.sb3 import _DemoSampler, latr_class, learn_episodes
from latr.teachers.policy import PolicyTeacher


@pytest.mark.parametrize("n_steps", [1, 4])
def test_the_target_lets_the_online_network_choose_and_the_target_network_value(
    monkeypatch, n_steps
):
    model = DoubleDQN(
        "MlpPolicy",
        gym.make(ENV_ID),
        **small_dqn_kwargs(target_update_interval=30, n_steps=n_steps),
    )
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
        # n-step rows bootstrap with gamma^k (k <= n: fewer where the episode ended)
        gamma = model.gamma if n_steps == 1 else b.discounts
        assert (b.discounts is None) == (n_steps == 1)
        if n_steps > 1:
            assert torch.isclose(gamma, torch.tensor(model.gamma**n_steps)).any()
        torch.testing.assert_close(backup, b.rewards + (1 - b.dones) * gamma * chosen)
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


def test_n_step_returns_for_the_replay_and_for_d_demo(monkeypatch):
    from latr.experiments.fast_sweep import dqn_params
    from latr.learners.errors import LATRError

    settings = DQNSettings(n_steps=5, learning_starts=0)
    spec = TrainSpec(env_id=ENV_ID, algorithm="dqn", latr=None, seed=0, episodes=1, dqn=settings)
    model = build_model(spec, gym.make(ENV_ID), None)
    assert model.n_steps == 5 and isinstance(model.replay_buffer, NStepReplayBuffer)
    with pytest.raises(LATRError, match="n_steps must be an int >= 1"):
        DQNSettings(n_steps=0)
    with pytest.raises(LATRError, match="one-step updates"):
        dqn_params(settings)

    teacher = PolicyTeacher(balance, ENV_ID, seed=0, success_only=False)
    config = LATRConfig(window=1, interval=2, improve_threshold=float("inf"), n_demo_ini=2)
    model = latr_class(DoubleDQN)(
        "MlpPolicy",
        gym.make(ENV_ID),
        latr_config=config,
        teacher=teacher,
        **small_dqn_kwargs(n_steps=5),
    )
    demo_batches = []
    sample = _DemoSampler.sample

    def recorded(self, batch_size, env=None):
        demo_batches.append(sample(self, batch_size, env))
        return demo_batches[-1]

    monkeypatch.setattr(_DemoSampler, "sample", recorded)
    learn_episodes(model, 6)
    assert model.latr.demo_updates > 0 and demo_batches
    # the updates from D_demo bootstrap 5 frames ahead too, within each demonstration
    discounts = torch.cat([b.discounts for b in demo_batches])
    assert torch.isclose(discounts, torch.tensor(model.gamma**5)).float().mean() > 0.5
    assert (discounts <= model.gamma + 1e-6).all()
    # a one-step learner's D_demo rows carry no discounts (SB3 applies gamma)
    assert _DemoSampler(model.latr, model.device).sample(4).discounts is None
