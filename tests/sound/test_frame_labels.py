"""Per-frame labels of a stroke data set, and the training's window-label modes."""

import dataclasses

import numpy as np
import pytest

from latr.sound.audio import SoundError
from latr.sound.classifier import NINConfig
from latr.sound.dataset import StrokeDataset, demo_dataset
from latr.sound.training import TrainConfig, train_classifier, window_targets

TINY = NINConfig(channels=(4, 4, 4))


def _with_frames(data: StrokeDataset, frames: tuple[np.ndarray, ...]) -> StrokeDataset:
    return StrokeDataset(
        data.audio, data.labels, data.kinds, data.source, data.start_samples, frames
    )


@pytest.fixture(scope="module")
def strokes():
    """10 short demo strokes (5 good, 5 skating); frame labels: a good stroke's first half."""
    data = demo_dataset(10, np.random.default_rng(3), duration=0.4, poor=("skating",))
    n = [(a.size - s) // 320 for a, s in zip(data.audio, data.start_samples, strict=True)]
    frames = tuple(
        (np.arange(k) < k // 2) & bool(label) for k, label in zip(n, data.labels, strict=True)
    )
    return _with_frames(data, frames)


def test_frame_labels_survive_a_file_and_change_the_hash(strokes, tmp_path):
    back = StrokeDataset.load(strokes.save(tmp_path / "s.npz"))
    assert back.frame_labels is not None
    for a, b in zip(strokes.frame_labels, back.frame_labels, strict=True):
        assert a.dtype == bool and np.array_equal(a, b)
    assert back.sha256() == strokes.sha256()
    plain = _with_frames(strokes, None)
    assert plain.sha256() != strokes.sha256()
    assert StrokeDataset.load(plain.save(tmp_path / "p.npz")).frame_labels is None
    assert strokes.subset([7, 2]).frame_labels[1].tolist() == strokes.frame_labels[2].tolist()


def test_bad_frame_labels_are_refused(strokes, tmp_path):
    with pytest.raises(SoundError, match="every stroke or none"):
        _with_frames(strokes, strokes.frame_labels[:3])
    with pytest.raises(SoundError, match="stroke 0: per-frame labels must be 0/1"):
        _with_frames(strokes, (np.full(20, 2), *strokes.frame_labels[1:]))
    path = strokes.save(tmp_path / "s.npz")
    with np.load(path) as z:
        arrays = dict(z)
    arrays.pop("frame_counts")
    np.savez(tmp_path / "half.npz", **arrays)
    with pytest.raises(SoundError, match=r"half\.npz: frame_labels and frame_counts come together"):
        StrokeDataset.load(tmp_path / "half.npz")
    arrays["frame_counts"] = np.ones(len(strokes), np.int64)
    np.savez(tmp_path / "odd.npz", **arrays)
    with pytest.raises(SoundError, match=r"odd\.npz: frame_labels .* do not match 10 strokes"):
        StrokeDataset.load(tmp_path / "odd.npz")


def test_window_targets_per_mode():
    stroke = np.array([1, 1, 1, 0, 0, 0])
    frame = np.array([1, 0, 1, 0, 1, 0])
    y, used = window_targets(stroke, frame, "stroke")
    assert y.tolist() == stroke.tolist() and used.all()
    y, used = window_targets(stroke, frame, "clean")
    assert y.tolist() == stroke.tolist() and used.tolist() == [1, 0, 1, 1, 0, 1]
    y, used = window_targets(stroke, frame, "frame")
    assert y.tolist() == frame.tolist() and used.all()
    with pytest.raises(SoundError, match="must be one of"):
        window_targets(stroke, frame, "oracle")


def test_training_modes_use_the_frame_labels(strokes):
    cfg = TrainConfig(epochs=1, network=TINY)
    auto = train_classifier(strokes, cfg, seed=0)
    assert auto.judge.info["training"]["window_labels"] == "clean"
    assert 0.0 <= auto.val_frame_accuracy <= 1.0
    assert auto.val_stroke_good is not None
    # a good stroke's share of good frames is its first half, a skating stroke's is 0
    labels = strokes.labels[auto.val_strokes]
    assert np.all(auto.val_stroke_good[labels == 0] == 0)
    assert np.all(
        (auto.val_stroke_good[labels == 1] > 0.4) & (auto.val_stroke_good[labels == 1] < 0.6)
    )
    frame = train_classifier(strokes, dataclasses.replace(cfg, window_labels="frame"), seed=0)
    assert frame.judge.info["training"]["window_labels"] == "frame"
    # the same split and frames, other targets: the weights differ
    assert frame.val_strokes.tolist() == auto.val_strokes.tolist()
    assert frame.history[0].train_loss != auto.history[0].train_loss


def test_modes_that_need_frame_labels_say_so():
    plain = demo_dataset(10, np.random.default_rng(3), duration=0.4, poor=("skating",))
    result = train_classifier(plain, TrainConfig(epochs=1, network=TINY), seed=0)
    assert result.judge.info["training"]["window_labels"] == "stroke"
    assert np.isnan(result.val_frame_accuracy) and result.val_stroke_good is None
    with pytest.raises(SoundError, match=r"needs per-frame labels.*--from-env"):
        train_classifier(plain, TrainConfig(epochs=1, network=TINY, window_labels="clean"))
    with pytest.raises(SoundError, match="window_labels must be one of"):
        TrainConfig(window_labels="oracle")
