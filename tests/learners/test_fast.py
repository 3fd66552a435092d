"""The fast backend: a batch of runs equals the runs made one at a time, and it is DQN/LATR."""

import math
from dataclasses import replace

import gymnasium as gym
import numpy as np
import pytest
import torch
from scipy import stats

from conftest import balance, small_dqn_kwargs
from latr.core.loop import LATRConfig
from latr.envs import ENV_ID
from latr.learners.fast import DQNParams, FastDQN, RunSpec
from latr.learners.sb3 import LATRDQN, learn_episodes
from latr.teachers.policy import PolicyTeacher

SMALL = DQNParams(net_arch=(16, 16), learning_starts=40, batch_size=16, target_update_interval=50)
CFG = LATRConfig(window=1, interval=2, improve_threshold=math.inf, n_demo_ini=3, decay_ratio=1)


def _make_env():
    return gym.make(ENV_ID)


def _specs(seeds):
    """LATR runs taught by a controller, and plain DQN for odd seeds."""
    return [
        RunSpec(s)
        if s % 2
        else RunSpec(s, CFG, PolicyTeacher(balance, ENV_ID, seed=s, success_only=False))
        for s in seeds
    ]


def test_a_batch_equals_its_runs_made_one_at_a_time_in_float64():
    torch.set_num_threads(1)
    seeds = [0, 1, 2]
    batch = FastDQN(_make_env, _specs(seeds), SMALL, 5000, torch.float64)
    batch.learn_episodes(8)
    assert batch.timesteps.sum() >= 300  # a few hundred frames in all, updates from frame 41
    assert sum(e.requested for e in batch.episodes[0]) == 3  # taught at e = 4, 6, 8
    for i, s in enumerate(seeds):
        one = FastDQN(_make_env, _specs([s]), SMALL, 5000, torch.float64)
        one.learn_episodes(8)
        assert batch.episodes[i] == one.episodes[0]  # every logged field, exactly
        assert batch.updates[i] == one.updates[0]
        for p, q in zip(batch.run_params(i), one.run_params(0), strict=True):
            np.testing.assert_allclose(p.numpy(), q.numpy(), rtol=0, atol=1e-12)
    # runs of different kinds differ: their updates are their own
    assert batch.updates[0] > batch.updates[1]  # LATR's demonstration updates


def test_demonstration_updates_follow_n_demo_and_runs_stop_at_their_last_episode():
    batch = FastDQN(_make_env, _specs([0, 2]), SMALL, 5000)
    records = []
    batch.learn_episodes(8, on_episode=lambda r, rec: records.append((r, rec.episode)))
    for r in (0, 1):
        eps = batch.episodes[r]
        assert [e.episode for e in eps] == list(range(1, 9))
        assert [e.n_demo for e in eps[3:]] == [3, 2, 3, 2, 3]  # taught at e = 4, 6, 8
        # N_demo updates per frame (every frame: the warm-up allows them too)
        assert all(e.demo_updates == e.n_demo * e.length for e in eps)
    assert sorted(records) == [(r, e) for r in (0, 1) for e in range(1, 9)]
    batch.learn_episodes(2)  # a second call continues every run
    assert [len(e) for e in batch.episodes] == [10, 10]


@pytest.mark.slow
def test_fast_and_sb3_backends_play_alike_on_the_pendulum():
    """Ten seeds each of the same DQN over 20 episodes: episode lengths of one distribution.

    The learning curves of the whole reproduction are compared by a command (see the README).
    """
    torch.set_num_threads(1)
    seeds = range(10)
    dqn = DQNParams(net_arch=(32, 32), learning_starts=0, batch_size=16, target_update_interval=100)
    fast = FastDQN(_make_env, [RunSpec(s) for s in seeds], dqn, 20_000)
    fast.learn_episodes(20)
    fast_len = [np.mean([e.length for e in eps[5:]]) for eps in fast.episodes]
    sb3_len = []
    for s in seeds:
        kwargs = small_dqn_kwargs(seed=s)
        model = LATRDQN("MlpPolicy", gym.make(ENV_ID), latr_config=LATRConfig(), **kwargs)
        learn_episodes(model, 20)
        sb3_len.append(np.mean([h.length for h in model.latr.history[5:]]))
    assert stats.mannwhitneyu(fast_len, sb3_len).pvalue > 0.01
    assert abs(np.mean(fast_len) - np.mean(sb3_len)) < 0.3 * np.mean(sb3_len)


@pytest.mark.parametrize("activation", ["tanh", "relu"])
def test_hand_written_gradients_equal_autograd(activation):
    from latr.learners.fast import _init_params, huber_grads

    gen = torch.Generator().manual_seed(0)
    params = _init_params([4, 7, 5, 3], [1, 2], torch.float64)
    obs = 3 * torch.randn(2, 9, 4, generator=gen, dtype=torch.float64)
    actions = torch.randint(0, 3, (2, 9), generator=gen)
    backup = 2 * torch.randn(2, 9, generator=gen, dtype=torch.float64)  # errors past +-1 too
    leaves = [p.clone().requires_grad_(True) for p in params]
    h = obs
    for i in range(3):
        h = torch.baddbmm(leaves[2 * i + 1], h, leaves[2 * i])
        if i < 2:
            h = torch.tanh(h) if activation == "tanh" else torch.relu(h)
    q = h.gather(2, actions[..., None]).squeeze(2)
    loss = torch.nn.functional.smooth_l1_loss(q, backup, reduction="none").mean(dim=1).sum()
    expected = torch.autograd.grad(loss, leaves)
    got = huber_grads(params, obs, actions, backup, activation)
    for g, e in zip(got, expected, strict=True):
        np.testing.assert_allclose(g.numpy(), e.numpy(), rtol=1e-12, atol=1e-14)


@pytest.mark.parametrize("double", [False, True])
def test_the_target_is_dqns_or_double_dqns(double, monkeypatch):
    """DQN backs up max_a Q_target(s', a); Double DQN Q_target(s', argmax_a Q_online(s', a))."""
    import latr.learners.fast as fast

    params = replace(SMALL, double=double, gamma=0.9)
    batch = FastDQN(_make_env, [RunSpec(0), RunSpec(1)], params, 5000, torch.float64)
    gen = torch.Generator().manual_seed(0)
    batch.target = [
        t + 0.3 * torch.randn(t.shape, generator=gen, dtype=t.dtype) for t in batch.target
    ]
    obs, nxt = (torch.randn(2, 16, 4, generator=gen, dtype=torch.float64) for _ in range(2))
    actions = torch.randint(0, 2, (2, 16), generator=gen)
    rewards = torch.randn(2, 16, generator=gen, dtype=torch.float64)
    dones = (torch.rand(2, 16, generator=gen) < 0.3).double()
    q_target = batch.q_values(batch.target, nxt)
    q_online = batch.q_values(batch.params, nxt)
    if double:
        next_q = q_target.gather(2, q_online.argmax(dim=2, keepdim=True))[..., 0]
        assert not torch.equal(next_q, q_target.max(dim=2).values)  # the two targets differ here
    else:
        next_q = q_target.max(dim=2).values
    seen = []
    real = fast.huber_grads
    monkeypatch.setattr(
        fast, "huber_grads", lambda p, o, a, b, act: seen.append(b) or real(p, o, a, b, act)
    )
    batch._update(np.arange(2), (obs, actions, rewards, nxt, dones))
    torch.testing.assert_close(seen[0], rewards + (1 - dones) * 0.9 * next_q, rtol=0, atol=1e-12)
