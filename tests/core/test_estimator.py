import gymnasium as gym
import numpy as np
import pytest
import torch

from latr.core.estimator import ActionEstimator, EstimatorConfig, EstimatorError


def _discrete_data(n: int, rng: np.random.Generator):
    # s' = s + 0.1 * (2a - 1) * e_1 + noise on the other coordinates: a is recoverable from s' - s
    obs = rng.normal(size=(n, 4)).astype(np.float32)
    a = rng.integers(0, 2, size=(n, 1))
    nxt = obs + 0.01 * rng.normal(size=(n, 4)).astype(np.float32)
    nxt[:, 1] += 0.1 * (2 * a[:, 0] - 1)
    return obs, nxt, a


def test_classifier_learns_discrete_action():
    rng = np.random.default_rng(0)
    obs, nxt, a = _discrete_data(3000, rng)
    est = ActionEstimator(
        gym.spaces.Box(-np.inf, np.inf, (4,)),
        gym.spaces.Discrete(2),
        EstimatorConfig(fit_steps=200),
    )
    before = est.score(obs, nxt, a)
    res = est.fit(obs, nxt, a, rng)
    assert res.n_train == 3000 - 300
    assert res.score > 0.95 and res.score > before
    pred = est.predict(obs[:5], nxt[:5])
    assert pred.shape == (5, 1) and pred.dtype == np.int64


def test_regressor_learns_box_action():
    rng = np.random.default_rng(1)
    obs = rng.normal(size=(3000, 3)).astype(np.float32)
    a = rng.uniform(-1, 1, size=(3000, 2)).astype(np.float32)
    nxt = obs.copy()
    nxt[:, :2] += 0.05 * a
    est = ActionEstimator(
        gym.spaces.Box(-np.inf, np.inf, (3,)),
        gym.spaces.Box(-1, 1, (2,)),
        EstimatorConfig(fit_steps=400),
    )
    res = est.fit(obs, nxt, a, rng)
    assert res.score > 0.9
    assert est.predict(obs[:3], nxt[:3]).shape == (3, 2)


def test_holdout_rows_are_never_trained_on():
    est = ActionEstimator(gym.spaces.Box(-1, 1, (1,)), gym.spaces.Discrete(2))
    rows = est._train_rows(np.arange(90))
    assert len(set(rows)) == 90 and not np.any(rows % 10 == 0) and rows.max() == 99


def test_network_shape_and_rng_isolation():
    torch.manual_seed(123)
    expected = torch.rand(3)
    torch.manual_seed(123)
    est = ActionEstimator(gym.spaces.Box(-1, 1, (4,)), gym.spaces.Discrete(3))
    rng = np.random.default_rng(0)
    o = rng.normal(size=(50, 4)).astype(np.float32)
    est.fit(o, o, rng.integers(0, 3, (50, 1)), rng)
    assert torch.equal(torch.rand(3), expected)  # global torch RNG untouched
    layers = [m for m in est.net if isinstance(m, torch.nn.Linear)]
    assert [(m.in_features, m.out_features) for m in layers] == [(8, 100), (100, 3)]
    assert isinstance(est.net[1], torch.nn.ReLU)


def test_state_dict_round_trip():
    rng = np.random.default_rng(2)
    obs, nxt, a = _discrete_data(500, rng)
    space = gym.spaces.Box(-np.inf, np.inf, (4,))
    est = ActionEstimator(space, gym.spaces.Discrete(2))
    est.fit(obs, nxt, a, rng)
    other = ActionEstimator(space, gym.spaces.Discrete(2), EstimatorConfig(seed=5))
    other.load_state_dict(est.state_dict())
    np.testing.assert_array_equal(other.predict(obs, nxt), est.predict(obs, nxt))


def test_unsupported_space():
    with pytest.raises(EstimatorError, match="Discrete, Box"):
        ActionEstimator(gym.spaces.Box(-1, 1, (2,)), gym.spaces.MultiBinary(3))
