import dataclasses
import math

import gymnasium as gym
import numpy as np
import pytest
import torch
from stable_baselines3 import DQN, TD3

from conftest import NeverTeaches, balance
from latr.core.teacher import TeachingError
from latr.envs import ENV_ID
from latr.learners.sb3 import (
    LATRDQN,
    LATRConfig,
    LATRError,
    algorithm_class,
    latr_class,
    learn_episodes,
    load_agent,
    save_agent,
)
from latr.teachers.policy import PolicyTeacher


def _params(model) -> list[torch.Tensor]:
    return [p.detach().clone() for p in model.policy.parameters()]


def _episode_rewards(model) -> list[float]:
    return [ep["r"] for ep in model.ep_info_buffer]


def test_without_teacher_identical_to_plain_dqn(dqn_kwargs):
    plain = DQN("MlpPolicy", gym.make(ENV_ID), **dqn_kwargs)
    learn_episodes(plain, 25)
    latr = LATRDQN("MlpPolicy", gym.make(ENV_ID), teacher=None, **dqn_kwargs)
    learn_episodes(latr, 25)
    assert latr.num_timesteps == plain.num_timesteps
    assert latr._n_updates == plain._n_updates > 0
    for a, b in zip(_params(plain), _params(latr), strict=True):
        assert torch.equal(a, b)
    assert [h.reward for h in latr.latr.history] == [float(r) for r in _episode_rewards(plain)]
    assert latr.latr.n_requests == 0


def test_teaching_schedule_and_update_count(dqn_kwargs, teacher):
    # k = 1, m = 2: first check with 3 rewards at e = 4, then every 2nd episode (ir = inf asks).
    cfg = LATRConfig(window=1, interval=2, improve_threshold=math.inf, n_demo_ini=3, decay_ratio=1)
    model = LATRDQN("MlpPolicy", gym.make(ENV_ID), latr_config=cfg, teacher=teacher, **dqn_kwargs)
    learn_episodes(model, 9)
    h = model.latr.history
    assert [r.episode for r in h] == list(range(1, 10))
    assert [r.requested for r in h] == [e >= 4 and e % 2 == 0 for e in range(1, 10)]
    assert all(r.taught == r.requested for r in h)
    # N_demo = floor(3 - (e - e_prev)): taught at 4, 6, 8 -> 3, 2, 3, 2, 3, 2 from e = 4
    assert [r.n_demo for r in h] == [0, 0, 0, 3, 2, 3, 2, 3, 2]
    # learning_starts = 0: each frame 1 replay update + N_demo demonstration updates
    assert model._n_updates == sum(r.length * (1 + r.n_demo) for r in h)
    assert model.latr.n_requests == model.latr.n_taught == 3
    assert model.latr.demo_buffer.n_demonstrations == 3
    assert len(model.latr.demo_buffer) == sum(ev.transitions for ev in model.latr.events)
    assert h[-1].demo_transitions == 3 * 200  # the hand-written teacher always stands 200 frames
    # the estimator learns CartPole's action from (s, s'): high held-out accuracy and labels
    assert h[-1].estimator_score > 0.9
    assert h[-1].demo_accuracy > 0.9
    assert model.logger.name_to_value["teaching/requests"] == 3


def test_failed_teaching_stores_nothing(dqn_kwargs):
    teacher = NeverTeaches()
    cfg = LATRConfig(window=1, interval=1, improve_threshold=math.inf)
    model = LATRDQN("MlpPolicy", gym.make(ENV_ID), latr_config=cfg, teacher=teacher, **dqn_kwargs)
    learn_episodes(model, 6)
    assert teacher.calls == 3  # e = 4, 5, 6
    assert model.latr.n_requests == 3 and model.latr.n_taught == 0
    assert [ev.outcome for ev in model.latr.events] == ["failed"] * 3
    assert len(model.latr.demo_buffer) == 0
    assert all(r.n_demo == 0 for r in model.latr.history)


def test_ir_zero_never_requests(dqn_kwargs, teacher):
    cfg = LATRConfig(window=1, interval=1, improve_threshold=0.0)
    model = LATRDQN("MlpPolicy", gym.make(ENV_ID), latr_config=cfg, teacher=teacher, **dqn_kwargs)
    learn_episodes(model, 8)
    assert model.latr.n_requests == 0


def test_train_twice_identical(dqn_kwargs):
    cfg = LATRConfig(window=1, interval=2, improve_threshold=10.0)

    def run():
        t = PolicyTeacher(balance, ENV_ID, seed=0)
        m = LATRDQN("MlpPolicy", gym.make(ENV_ID), latr_config=cfg, teacher=t, **dqn_kwargs)
        learn_episodes(m, 10)
        return m

    a, b = run(), run()
    assert a.latr.history == b.latr.history
    for x, y in zip(_params(a), _params(b), strict=True):
        assert torch.equal(x, y)


def test_save_load_round_trip(tmp_path, dqn_kwargs, teacher):
    cfg = LATRConfig(window=1, interval=2, improve_threshold=math.inf)
    model = LATRDQN("MlpPolicy", gym.make(ENV_ID), latr_config=cfg, teacher=teacher, **dqn_kwargs)
    learn_episodes(model, 6)
    save_agent(model, tmp_path / "agent")
    save_agent(model, tmp_path / "agent")  # overwriting keeps one complete copy
    assert sorted(p.name for p in tmp_path.iterdir()) == ["agent"]
    back = load_agent(tmp_path / "agent", env=gym.make(ENV_ID), teacher=teacher)
    assert isinstance(back, LATRDQN)
    assert back.latr.config == cfg
    assert back.latr.history == model.latr.history
    assert back.latr.events == model.latr.events
    np.testing.assert_array_equal(back.latr.demo_buffer.actions, model.latr.demo_buffer.actions)
    np.testing.assert_array_equal(
        back.latr.demo_buffer.observations, model.latr.demo_buffer.observations
    )
    obs = model.latr.demo_buffer.observations[:50]
    np.testing.assert_array_equal(
        back.predict(obs, deterministic=True)[0], model.predict(obs, deterministic=True)[0]
    )
    np.testing.assert_array_equal(
        back.latr.estimator.predict(obs, obs), model.latr.estimator.predict(obs, obs)
    )
    learn_episodes(back, 2, reset_num_timesteps=False)
    assert back.latr.history[-1].episode == 8


def test_plain_agent_save_load(tmp_path, dqn_kwargs):
    model = DQN("MlpPolicy", gym.make(ENV_ID), **dqn_kwargs)
    model.learn(50)
    save_agent(model, tmp_path / "dqn")
    assert type(load_agent(tmp_path / "dqn")) is DQN
    with pytest.raises(LATRError, match="not a saved agent"):
        load_agent(tmp_path)


def test_teacher_space_mismatch(dqn_kwargs):
    wrong = PolicyTeacher(lambda o: 0, "MountainCar-v0", seed=0)
    with pytest.raises(TeachingError, match="observation space"):
        LATRDQN("MlpPolicy", gym.make(ENV_ID), teacher=wrong, **dqn_kwargs)


def test_bad_config_and_algorithm():
    with pytest.raises(ValueError, match="improve threshold"):
        LATRConfig(improve_threshold=-1)
    with pytest.raises(ValueError, match="window"):
        LATRConfig(window=0)
    with pytest.raises(ValueError, match="interval"):
        LATRConfig(interval=0)
    with pytest.raises(LATRError, match="valid: ddpg, double_dqn, dqn, qrdqn, sac, td3"):
        algorithm_class("ppo")


def test_generality_td3_with_box_actions():
    """LATR over a continuous-action algorithm: the estimator becomes a regressor."""

    class RandomBoxTeacher:
        def __init__(self):
            self.env = gym.make("Pendulum-v1")
            self.observation_space = self.env.observation_space
            self.action_space = self.env.action_space
            self.teacher = PolicyTeacher(
                lambda o: np.array([-2.0 * o[2]], dtype=np.float32), self.env, success_only=False
            )

        def demonstrate(self, rng):
            return self.teacher.demonstrate(rng)

    cfg = LATRConfig(window=1, interval=1, improve_threshold=math.inf, n_demo_ini=2)
    LATRTD3 = latr_class(TD3)
    model = LATRTD3(
        "MlpPolicy",
        gym.make("Pendulum-v1", max_episode_steps=30),
        latr_config=cfg,
        teacher=RandomBoxTeacher(),
        learning_starts=10,
        seed=0,
        policy_kwargs=dict(net_arch=[16, 16]),
    )
    learn_episodes(model, 5)
    assert not model.latr.estimator.discrete
    assert model.latr.n_taught == 2  # e = 4, 5
    values = model.logger.name_to_value
    assert "estimator/r2" in values and values["estimator/demo_mse"] >= 0
    assert "estimator/demo_accuracy" not in values  # a squared error is not an accuracy
    # labels stay inside the buffer's action bounds, [-1, 1] (SB3 stores Box actions scaled)
    labels = model.latr.demo_buffer.actions[: len(model.latr.demo_buffer)]
    assert labels.min() >= -1.0 and labels.max() <= 1.0
    rec = model.latr.history[-1]
    assert rec.demo_clipped is not None and 0.0 <= rec.demo_clipped <= 1.0
    assert rec.demo_mse == pytest.approx(values["estimator/demo_mse"])
    # the hidden teacher actions are compared in the same scaled units: torque / 2
    known = model.latr.demo_buffer.hidden_actions[: len(model.latr.demo_buffer)]
    assert np.abs(known).max() <= 1.0


def test_box_estimates_are_clipped_into_the_bounds():
    """A regressor that extrapolates past the bounds is clipped, and the clipping is counted."""
    from latr.core.estimator import ActionEstimator

    obs_space = gym.spaces.Box(-1, 1, (3,))
    act_space = gym.spaces.Box(-2, 2, (1,))
    est = ActionEstimator(obs_space, act_space, bounds=(np.array([-1.0]), np.array([1.0])))
    obs = np.random.default_rng(0).uniform(-1, 1, (8, 3)).astype(np.float32)
    with torch.no_grad():
        est.net[2].bias.fill_(0.0)
        est.net[2].bias[0] = 5.0  # every raw estimate far above the upper bound
    out = est.estimate(obs, obs)
    assert np.all(out.actions == 1.0) and out.clipped.all()
    with torch.no_grad():
        est.net[2].weight.zero_()
        est.net[2].bias[0] = 0.25  # inside: nothing clipped
    out = est.estimate(obs, obs)
    np.testing.assert_allclose(out.actions, 0.25)
    assert not out.clipped.any()


def test_estimator_after_replay_ring_wraps(dqn_kwargs, teacher):
    cfg = LATRConfig(window=1, interval=2, improve_threshold=math.inf)
    kwargs = {**dqn_kwargs, "buffer_size": 150}
    model = LATRDQN("MlpPolicy", gym.make(ENV_ID), latr_config=cfg, teacher=teacher, **kwargs)
    learn_episodes(model, 12)
    assert model.replay_buffer.full
    assert model.latr.history[-1].estimator_score > 0.8


def test_hidden_labels_ablation_uses_the_teachers_true_actions(dqn_kwargs, teacher):
    cfg = LATRConfig(
        window=1, interval=2, improve_threshold=math.inf, n_demo_ini=1, demo_labels="hidden"
    )
    model = LATRDQN("MlpPolicy", gym.make(ENV_ID), latr_config=cfg, teacher=teacher, **dqn_kwargs)
    learn_episodes(model, 5)
    buf = model.latr.demo_buffer
    n = len(buf)
    assert n == 200 and buf.labelled and model.latr.n_taught == 1
    assert np.array_equal(buf.actions[:n], buf.hidden_actions[:n])
    assert model.latr.history[-1].demo_accuracy == 1.0
    # the estimator still learns and is still scored on its held-out replay transitions
    assert model.latr.history[-1].estimator_score > 0.5


def test_hidden_labels_need_a_teacher_that_records_them(dqn_kwargs, teacher):
    with pytest.raises(LATRError, match="demo_labels must be one of"):
        LATRConfig(demo_labels="true")

    class Silent:
        observation_space, action_space = teacher.observation_space, teacher.action_space

        def demonstrate(self, rng):
            demo = teacher.demonstrate(rng)
            return dataclasses.replace(demo, hidden_actions=None, source="a person")

    cfg = LATRConfig(window=1, interval=2, improve_threshold=math.inf, demo_labels="hidden")
    model = LATRDQN("MlpPolicy", gym.make(ENV_ID), latr_config=cfg, teacher=Silent(), **dqn_kwargs)
    with pytest.raises(LATRError, match=r"records none.*demo_labels='estimator'"):
        learn_episodes(model, 5)
