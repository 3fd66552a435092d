import numpy as np
import pytest

from latr.core.demo_buffer import DemonstrationBuffer
from latr.core.teacher import Demonstration, TeachingError


def _demo(start: float, n: int, with_actions: bool = True) -> Demonstration:
    obs = np.arange(start, start + n, dtype=np.float32)[:, None].repeat(2, axis=1)
    return Demonstration(
        obs=obs,
        next_obs=obs + 1,
        rewards=np.r_[np.zeros(n - 1), 1.0].astype(np.float32),
        terminated=np.zeros(n, dtype=bool),
        truncated=np.r_[np.zeros(n - 1), 1].astype(bool),
        hidden_actions=(np.arange(n) % 2)[:, None] if with_actions else None,
    )


class _Parity:
    """Estimator stand-in with a known rule: a = floor(s_0) mod 2."""

    def predict(self, obs, next_obs):
        return (np.floor(obs[:, 0]).astype(np.int64) % 2)[:, None]


def test_add_relabel_sample():
    buf = DemonstrationBuffer(10, (2,), (1,), np.int64)
    assert buf.add(_demo(0, 4)) == 4
    assert len(buf) == 4 and not buf.labelled
    with pytest.raises(RuntimeError):
        buf.sample(2, np.random.default_rng(0))
    buf.relabel(_Parity())
    assert buf.labelled
    np.testing.assert_array_equal(buf.actions[:4, 0], [0, 1, 0, 1])
    assert buf.label_accuracy() == 1.0
    batch = buf.sample(64, np.random.default_rng(0))
    assert batch.observations.shape == (64, 2) and batch.actions.shape == (64, 1)
    np.testing.assert_array_equal(batch.next_observations, batch.observations + 1)
    assert set(np.unique(batch.observations[:, 0])) <= {0.0, 1.0, 2.0, 3.0}


def test_ring_overwrites_oldest():
    buf = DemonstrationBuffer(5, (2,), (1,), np.int64)
    buf.add(_demo(0, 4))
    buf.add(_demo(100, 3))  # rows 4, 0, 1
    assert len(buf) == 5 and buf.full and buf.pos == 2
    np.testing.assert_array_equal(buf.observations[:, 0], [101, 102, 2, 3, 100])
    buf.add(_demo(200, 12))  # larger than capacity: keeps its last 5
    assert sorted(buf.observations[:, 0]) == [207, 208, 209, 210, 211]
    assert buf.n_demonstrations == 3


def test_save_load_round_trip(tmp_path):
    buf = DemonstrationBuffer(8, (2,), (1,), np.int64)
    buf.add(_demo(0, 6))
    buf.relabel(_Parity())
    buf.save(tmp_path / "demo.npz")
    assert [p.name for p in tmp_path.iterdir()] == ["demo.npz"]
    back = DemonstrationBuffer.load(tmp_path / "demo.npz")
    assert (len(back), back.pos, back.labelled, back.n_demonstrations) == (6, 6, True, 1)
    np.testing.assert_array_equal(back.actions, buf.actions)
    np.testing.assert_array_equal(back.observations, buf.observations)


def test_corrupt_file(tmp_path):
    p = tmp_path / "bad.npz"
    p.write_bytes(b"not a buffer")
    with pytest.raises(TeachingError, match="cannot read"):
        DemonstrationBuffer.load(p)
    np.savez(tmp_path / "partial.npz", observations=np.zeros((2, 2)))
    with pytest.raises(TeachingError, match="lacks"):
        DemonstrationBuffer.load(tmp_path / "partial.npz")


def test_shape_mismatch():
    buf = DemonstrationBuffer(8, (3,), (1,), np.int64)
    with pytest.raises(TeachingError, match="shape"):
        buf.add(_demo(0, 2))
