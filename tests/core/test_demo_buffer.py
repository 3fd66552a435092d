import dataclasses
import errno
import io
import os

import numpy as np
import pytest

from latr.core.demo_buffer import DemonstrationBuffer
from latr.core.estimator import Estimate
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

    def estimate(self, obs, next_obs):
        actions = (np.floor(obs[:, 0]).astype(np.int64) % 2)[:, None]
        return Estimate(actions, np.zeros(len(obs), dtype=bool))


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


def test_n_step_returns_stay_within_each_demonstration():
    buf = DemonstrationBuffer(6, (2,), (1,), np.int64)
    buf.add(_demo(0, 3))  # rows 0-2: rewards 0 0 1, truncated at row 2
    ended = dataclasses.replace(
        _demo(10, 4),
        rewards=np.array([1, 2, 3, 4], np.float32),
        terminated=np.array([0, 1, 0, 0], bool),  # terminated at its 2nd frame
        truncated=np.zeros(4, bool),
    )
    buf.add(ended)  # rows 3, 4, 5, 0: overwrites row 0 (the oldest), so rows 1, 2, 3, 4, 5, 0
    g = 0.5
    one, d1 = buf.get_n_step(np.arange(6), 1, g)
    plain = buf.get(np.arange(6))
    for a, b in zip(one, plain, strict=True):
        np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(d1, np.full(6, g))
    batch, disc = buf.get_n_step(np.array([1, 2, 3, 4, 5, 0]), 3, g)
    # row 1 (state 1): 0 + g * 1, then the truncation ends it: bootstrap from state 3, g^2
    # row 2 (state 2): 1, truncated: g^1; row 3 (state 10): 1 + g * 2, terminated at row 4
    # row 5 (state 12): 3 + g * 4, the newest row ends the window (state 13 is not stored)
    np.testing.assert_allclose(batch.rewards, [0.5, 1.0, 2.0, 2.0, 5.0, 4.0])
    np.testing.assert_allclose(disc, [g**2, g, g**2, g, g**2, g])
    np.testing.assert_array_equal(batch.next_observations[:, 0], [3, 3, 12, 12, 14, 14])
    np.testing.assert_array_equal(batch.terminated, [0, 0, 1, 1, 0, 0])
    np.testing.assert_array_equal(batch.truncated, [1, 1, 0, 0, 0, 0])
    np.testing.assert_array_equal(batch.observations[:, 0], [1, 2, 10, 11, 12, 13])
    # a demonstration that ends without an episode end: the next one's first state breaks it
    cut = DemonstrationBuffer(8, (2,), (1,), np.int64)
    cut.add(dataclasses.replace(_demo(0, 2), truncated=np.zeros(2, bool)))
    cut.add(_demo(50, 2))
    batch, disc = cut.get_n_step(np.array([1]), 3, g)
    assert batch.rewards[0] == 1.0 and disc[0] == g and batch.next_observations[0, 0] == 2
    with pytest.raises(ValueError, match="n_steps"):
        cut.get_n_step(np.array([0]), 0, g)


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
    np.save(tmp_path / "single.npy", np.zeros(3))  # an array, not an .npz of arrays
    with pytest.raises(TeachingError, match="cannot read") as err:
        DemonstrationBuffer.load(tmp_path / "single.npy")
    assert str(tmp_path / "single.npy") in str(err.value)
    np.savez(tmp_path / "partial.npz", observations=np.zeros((2, 2)))
    with pytest.raises(TeachingError, match="lacks"):
        DemonstrationBuffer.load(tmp_path / "partial.npz")


def _saved_buffer(path):
    """A real buffer file (not relabelled: the estimator plays no part in the file format)."""
    buf = DemonstrationBuffer(8, (2,), (1,), np.int64)
    buf.add(_demo(0, 6))
    buf.actions[:6, 0] = np.arange(6) % 2  # some non-zero actions to corrupt
    buf.save(path)
    return buf


def _same(a, b):
    fields = ("observations", "next_observations", "actions", "rewards", "terminated")
    fields += ("truncated", "hidden_actions", "hidden_known")
    meta = ("capacity", "pos", "full", "labelled", "n_demonstrations")
    return all(np.array_equal(getattr(a, k), getattr(b, k)) for k in fields) and all(
        getattr(a, k) == getattr(b, k) for k in meta
    )


def test_truncated_or_flipped_real_file_raises_teaching_error(tmp_path, damage):
    good = tmp_path / "good.npz"
    _saved_buffer(good)
    raw = good.read_bytes()
    for name, content in [
        ("half.npz", raw[: len(raw) // 2]),
        ("tail.npz", raw[:-10]),
        ("flipped_data.npz", damage.flip(raw, damage.middle_of_largest_member(good))),
    ]:
        bad = tmp_path / name
        bad.write_bytes(content)
        # TeachingError only: a raw BadZipFile / zlib.error / EOFError would escape pytest.raises
        with pytest.raises(TeachingError, match="cannot read demonstration buffer") as err:
            DemonstrationBuffer.load(bad)
        assert str(bad) in str(err.value)  # names the file


def test_any_flipped_byte_raises_teaching_error_or_loads_the_same_buffer(tmp_path, damage):
    # Bytes of zip bookkeeping that the reader ignores (time stamps, attributes) may change
    # without effect; every other corruption must surface as TeachingError, never as a raw
    # zipfile / zlib / NotImplementedError, and never as silently different contents.
    good = tmp_path / "good.npz"
    buf = _saved_buffer(good)
    raw = good.read_bytes()
    bad = tmp_path / "bad.npz"
    raised = 0
    for at in range(len(raw)):
        bad.write_bytes(damage.flip(raw, at))
        try:
            back = DemonstrationBuffer.load(bad)
        except TeachingError as err:
            assert str(bad) in str(err), at
            raised += 1
        else:
            assert _same(back, buf), at
    assert raised > len(raw) // 2  # most bytes matter: the sweep did corrupt the file


def test_write_error_midway_keeps_the_old_file(tmp_path, monkeypatch):
    path = tmp_path / "demo.npz"
    _saved_buffer(path)
    before = path.read_bytes()
    bigger = DemonstrationBuffer(8, (2,), (1,), np.int64)
    bigger.add(_demo(10, 8))
    real = np.savez_compressed

    def disk_full_after_half(file, *args, **kwds):
        whole = io.BytesIO()
        real(whole, *args, **kwds)
        file.write(whole.getvalue()[: len(whole.getvalue()) // 2])
        file.flush()
        raise OSError(errno.ENOSPC, "No space left on device (injected)")

    def replace_fails(src, dst):
        raise OSError(errno.EXDEV, "os.replace failed (injected)")

    failures = [(np, "savez_compressed", disk_full_after_half), (os, "replace", replace_fails)]
    for module, name, fake in failures:
        with monkeypatch.context() as patch:
            patch.setattr(module, name, fake)
            with pytest.raises(OSError, match="injected"):
                bigger.save(path)
        assert [p.name for p in tmp_path.iterdir()] == ["demo.npz"]  # no temp file left
        assert path.read_bytes() == before
        assert len(DemonstrationBuffer.load(path)) == 6  # the old buffer, still loadable
    with monkeypatch.context() as patch:
        patch.setattr(np, "savez_compressed", disk_full_after_half)
        with pytest.raises(OSError, match="injected"):
            bigger.save(tmp_path / "new.npz")
    assert [p.name for p in tmp_path.iterdir()] == ["demo.npz"]  # no new file, no temp


def test_shape_mismatch():
    buf = DemonstrationBuffer(8, (3,), (1,), np.int64)
    with pytest.raises(TeachingError, match="shape"):
        buf.add(_demo(0, 2))
