"""The saw's reward classifier: network, data set, split, training, files, judge, CLI."""

import json
import shutil

import numpy as np
import pytest
import torch
from torch import nn
from typer.testing import CliRunner

from latr.cli import app
from latr.sound import classifier as clf
from latr.sound.audio import SAMPLE_RATE, SoundError
from latr.sound.classifier import (
    NIN,
    FrameSpec,
    NINConfig,
    SawJudge,
    install_classifier,
    load_classifier,
    save_classifier,
)
from latr.sound.dataset import StrokeDataset, demo_dataset, split_by_stroke
from latr.sound.spectrogram import frame_windows
from latr.sound.training import TrainConfig, ranking_auc, stroke_accuracy, train_classifier

runner = CliRunner()
TINY = NINConfig(channels=(8, 8, 8))


@pytest.fixture(scope="module")
def easy_strokes():
    """24 demo strokes (12 good, 12 skating) through the nominal synthesiser."""
    return demo_dataset(24, np.random.default_rng(0), poor=("skating",), randomize=False)


@pytest.fixture(scope="module")
def trained(easy_strokes):
    cfg = TrainConfig(epochs=3, batch_size=32, learning_rate=3e-3, network=TINY)
    return train_classifier(easy_strokes, cfg, seed=0)


@pytest.fixture
def saved(tmp_path):
    """An untrained tiny judge saved in tmp_path/w: (pt, json)."""
    judge = SawJudge(NIN(NINConfig(channels=(4, 4, 4))))
    pt = save_classifier(judge, tmp_path / "w")
    return pt, pt.with_suffix(".json")


# ---- network -----------------------------------------------------------------------------
def test_nin_shapes_block_by_block():
    net = NIN()
    shapes = []
    for block in net.blocks:
        block[-1].register_forward_hook(lambda m, i, o: shapes.append(tuple(o.shape)))
    out = net(torch.zeros(5, 64, 14))
    assert out.shape == (5, 2)
    assert shapes == [(5, 16, 64, 14), (5, 32, 32, 7), (5, 2, 16, 3)]  # pooled between blocks
    assert net(torch.zeros(3, 1, 64, 14)).shape == (3, 2)
    assert net.n_parameters() == 20994  # the module docstring's table
    assert not any(isinstance(m, nn.Linear) for m in net.modules())  # GAP, no dense layer
    assert {n for n, _ in net.named_buffers()} == {"input_mean", "input_std"}


def test_nin_normalises_its_input_per_band():
    net = NIN(TINY).eval()
    x = torch.randn(4, 64, 14) * 7.0 - 60.0
    mean, std = np.linspace(-70, -50, 64), np.linspace(3, 9, 64)
    net.set_normalisation(mean, std)
    shifted = NIN(TINY).eval()
    z = (x - torch.tensor(mean, dtype=torch.float32)[:, None]) / torch.tensor(
        std, dtype=torch.float32
    )[:, None]
    torch.testing.assert_close(net(x), shifted(z), rtol=1e-5, atol=1e-5)
    with pytest.raises(SoundError, match="std > 0"):
        net.set_normalisation(mean, np.zeros(64))


def test_nin_draws_from_its_generator_only():
    state = torch.random.get_rng_state()
    a = NIN(TINY, torch.Generator().manual_seed(3))
    b = NIN(TINY, torch.Generator().manual_seed(3))
    c = NIN(TINY, torch.Generator().manual_seed(4))
    x = torch.randn(2, 64, 14, generator=torch.Generator().manual_seed(0))
    a.train()
    y1 = a(x, generator=torch.Generator().manual_seed(9))
    y2 = a(x, generator=torch.Generator().manual_seed(9))
    assert torch.equal(torch.random.get_rng_state(), state)
    assert torch.equal(y1, y2)
    assert not torch.equal(y1, a(x, generator=torch.Generator().manual_seed(10)))  # dropout
    assert all(torch.equal(p, q) for p, q in zip(a.parameters(), b.parameters(), strict=True))
    assert not torch.equal(a.blocks[0][0].weight, c.blocks[0][0].weight)
    a.eval()
    assert torch.equal(a(x), a(x))


@pytest.mark.parametrize(
    ("kwargs", "text"),
    [
        ({"channels": (8, 8)}, "three ints"),
        ({"channels": (8, 0, 8)}, "three ints"),
        ({"dropout": 1.0}, "dropout"),
        ({"n_columns": 3}, "n_columns"),
        ({"n_classes": 3}, "n_classes"),
    ],
)
def test_nin_config_refuses_bad_sizes(kwargs, text):
    with pytest.raises(SoundError, match=text):
        NINConfig(**kwargs)


# ---- data set and split ------------------------------------------------------------------
def test_stroke_dataset_file_round_trip(tmp_path, easy_strokes):
    path = easy_strokes.save(tmp_path / "s.npz")
    back = StrokeDataset.load(path)
    assert back.kinds == easy_strokes.kinds and back.source == "demo"
    np.testing.assert_array_equal(back.labels, easy_strokes.labels)
    assert all(np.array_equal(a, b) for a, b in zip(back.audio, easy_strokes.audio, strict=True))
    assert back.sha256() == easy_strokes.sha256()
    assert easy_strokes.subset([0, 1]).sha256() != easy_strokes.sha256()
    assert easy_strokes.counts() == {
        "kinds": {"good": 12, "skating": 12},
        "labels": {"0": 12, "1": 12},
    }
    with np.load(path, allow_pickle=False) as z:
        assert sorted(z.files) == [
            "audio",
            "kinds",
            "labels",
            "lengths",
            "sample_rate",
            "source",
            "starts",
        ]
        assert z["audio"].dtype == np.float32 and int(z["sample_rate"]) == SAMPLE_RATE
    np.testing.assert_array_equal(back.start_samples, easy_strokes.start_samples)


def test_demo_strokes_begin_with_the_room_before_the_stroke(easy_strokes):
    # a causal window of frame 0 reads 1232 samples before the frame: 39 ticks of 2 ms
    assert easy_strokes.start_samples.tolist() == [1248] * 24
    assert all(a.size == 1248 + 25600 for a in easy_strokes.audio)
    pre = easy_strokes.audio[0][:1248]
    assert 0 < np.sqrt(np.mean(pre**2)) < np.sqrt(np.mean(easy_strokes.audio[0][1248:] ** 2))
    plain = demo_dataset(2, np.random.default_rng(0), duration=0.2, pre_roll=False)
    assert plain.start_samples.tolist() == [0, 0] and plain.audio[0].size == 3200


def test_stroke_dataset_refuses_starts_outside_the_recording():
    audio = (np.zeros(640, np.float32), np.zeros(640, np.float32))
    with pytest.raises(SoundError, match="starts at sample 640"):
        StrokeDataset(audio, np.array([1, 0]), ("a", "b"), starts=np.array([0, 640]))
    with pytest.raises(SoundError, match="one integer start per stroke"):
        StrokeDataset(audio, np.array([1, 0]), ("a", "b"), starts=np.array([0]))


def _write_npz(path, **arrays):
    np.savez(path, **arrays)
    return path


def _arrays(n=4, length=640, rate=SAMPLE_RATE):
    return dict(
        audio=np.zeros(n * length, np.float32),
        lengths=np.full(n, length, np.int64),
        labels=np.array([1, 0] * (n // 2), np.int64),
        kinds=np.array(["good", "bad"] * (n // 2)),
        sample_rate=np.int64(rate),
    )


@pytest.mark.parametrize(
    ("change", "text"),
    [
        ({"sample_rate": np.int64(44100)}, "44100 Hz"),
        ({"labels": np.array([1, 2, 0, 1])}, r"0 \(not expert\) or 1"),
        ({"lengths": np.array([640, 640, 640, 639])}, "add up"),
        ({"audio": np.zeros(2560, np.int16)}, "float samples"),
        ({"kinds": np.array([1, 2, 3, 4])}, "kinds"),
        ({"audio": np.full(2560, np.nan, np.float32)}, "non-finite"),
    ],
)
def test_stroke_dataset_refuses_bad_content(tmp_path, change, text):
    path = _write_npz(tmp_path / "d.npz", **{**_arrays(), **change})
    with pytest.raises(SoundError, match=text) as err:
        StrokeDataset.load(path)
    assert str(path) in str(err.value) and "\n" not in str(err.value)


def test_stroke_dataset_refuses_bad_files(tmp_path):
    cases = {
        "missing.npz": None,
        "garbage.npz": b"not a zip at all" * 10,
        "keys.npz": "keys",
        "pickle.npz": "pickle",
    }
    for name, content in cases.items():
        path = tmp_path / name
        if isinstance(content, bytes):
            path.write_bytes(content)
        elif content == "keys":
            _write_npz(path, audio=np.zeros(4, np.float32), other=np.zeros(2))
        elif content == "pickle":
            np.savez(path, **{**_arrays(), "kinds": np.array([{"a": 1}] * 4, dtype=object)})
        with pytest.raises(SoundError) as err:
            StrokeDataset.load(path)
        assert str(path) in str(err.value), name
    with pytest.raises(SoundError, match="lacks lengths, labels, kinds, sample_rate"):
        StrokeDataset.load(tmp_path / "keys.npz")


def test_split_keeps_strokes_whole_and_stratifies_by_kind():
    kinds = ["good"] * 20 + ["skating"] * 10 + ["binding"] * 5 + ["uneven"] * 5
    labels = np.array([int(k == "good") for k in kinds])
    data = StrokeDataset(tuple(np.zeros(320, np.float32) for _ in kinds), labels, tuple(kinds))
    train, val = split_by_stroke(data, 0.2, np.random.default_rng(1))
    assert np.intersect1d(train, val).size == 0
    assert sorted(np.concatenate([train, val]).tolist()) == list(range(40))
    assert len(val) == 8
    val_kinds = sorted(kinds[i] for i in val)
    assert val_kinds == ["binding"] + ["good"] * 4 + ["skating"] * 2 + ["uneven"]
    again, _ = split_by_stroke(data, 0.2, np.random.default_rng(1))
    np.testing.assert_array_equal(train, again)


def test_training_windows_never_share_a_stroke(trained, easy_strokes):
    train, val = trained.train_strokes, trained.val_strokes
    assert np.intersect1d(train, val).size == 0 and len(train) + len(val) == len(easy_strokes)
    info = trained.judge.info["training"]
    assert info["train_strokes"] == train.tolist() and info["val_strokes"] == val.tolist()
    assert len(val) == 5 and sorted(easy_strokes.labels[val]) == [0, 0, 0, 1, 1]


def test_split_refuses_one_label_and_too_few_strokes():
    def data(labels):
        return StrokeDataset(
            tuple(np.zeros(320, np.float32) for _ in labels),
            np.array(labels),
            tuple("good" if v else "poor" for v in labels),
        )

    with pytest.raises(SoundError, match="all 6 strokes are labelled 1"):
        split_by_stroke(data([1] * 6), 0.2, np.random.default_rng(0))
    with pytest.raises(SoundError, match="too few strokes"):
        split_by_stroke(data([1, 1, 0]), 0.2, np.random.default_rng(0))
    split_by_stroke(data([1, 1, 1, 1, 1, 0, 0, 0, 0, 0]), 0.2, np.random.default_rng(0))


# ---- training ----------------------------------------------------------------------------
def test_training_beats_chance_on_held_out_strokes(trained, easy_strokes):
    # 5 held-out strokes (2 good, 3 skating), 400 windows: saying "poor" always scores 0.6.
    # Measured: 0.915 per window with this seed, 0.787-0.915 with seeds 0-5; every expert
    # stroke had more expert-like frames than every skating one with each of these seeds.
    assert len(trained.history) == 3
    assert trained.val_window_accuracy > 0.75
    assert trained.val_stroke_auc == 1.0
    share, labels = trained.val_stroke_share, easy_strokes.labels[trained.val_strokes]
    assert share[labels == 1].min() > 0.4 and share[labels == 0].max() < 0.1
    assert trained.history[-1].train_loss < trained.history[0].train_loss
    assert trained.val_window_accuracy == trained.history[-1].val_window_accuracy


def test_training_is_deterministic_and_leaves_global_random_state_alone():
    data = demo_dataset(8, np.random.default_rng(5), duration=0.4)
    cfg = TrainConfig(epochs=1, network=NINConfig(channels=(4, 4, 4)))
    torch_state, np_state = torch.random.get_rng_state(), np.random.get_state()
    a, b = (train_classifier(data, cfg, seed=7) for _ in range(2))
    c = train_classifier(data, cfg, seed=8)
    assert torch.equal(torch.random.get_rng_state(), torch_state)
    assert np.random.get_state()[1].tolist() == np_state[1].tolist()
    sa, sb, sc = (r.judge.model.state_dict() for r in (a, b, c))
    assert all(torch.equal(sa[k], sb[k]) for k in sa)
    assert not all(torch.equal(sa[k], sc[k]) for k in sa)

    def timeless(h):  # all but the seconds (and the NaN of measures without frame labels)
        return [v for k, v in h._asdict().items() if k != "seconds" and v == v]

    assert [timeless(h) for h in a.history] == [timeless(h) for h in b.history]


def test_ranking_auc():
    truth = np.array([1, 1, 0, 0])
    assert ranking_auc(np.array([0.9, 0.8, 0.1, 0.2]), truth) == 1.0
    assert ranking_auc(np.array([0.1, 0.8, 0.5, 0.2]), truth) == 0.5
    assert ranking_auc(np.array([0.5, 0.5, 0.5, 0.5]), truth) == 0.5
    with pytest.raises(SoundError):
        ranking_auc(np.array([0.5]), np.array([1]))


def test_stroke_accuracy_counts_frames_against_the_threshold():
    expert = np.array([1, 1, 0, 0, 0, 1, 0, 0], bool)
    labels = np.array([1, 1, 1, 1, 0, 0, 0, 0])
    strokes = np.array([3, 3, 3, 3, 5, 5, 5, 5])
    acc, share, ids = stroke_accuracy(expert, labels, strokes, 0.5)
    assert ids.tolist() == [3, 5] and share.tolist() == [0.5, 0.25] and acc == 1.0
    assert stroke_accuracy(expert, labels, strokes, 0.6)[0] == 0.5


def test_training_refuses_bad_data():
    short = StrokeDataset(
        (np.zeros(100, np.float32), np.zeros(100, np.float32)), np.array([1, 0]), ("a", "b")
    )
    with pytest.raises(SoundError, match="less than one frame"):
        train_classifier(short)
    with pytest.raises(SoundError, match="seed"):
        train_classifier(short, seed=-1)


# ---- judge -------------------------------------------------------------------------------
def test_judge_on_windows_and_audio(trained, easy_strokes):
    judge = trained.judge
    assert judge.frames.causal  # as the hacksaw environment judges
    i = int(trained.val_strokes[0])
    audio, start = easy_strokes.audio[i], int(easy_strokes.start_samples[i])
    windows = frame_windows(audio, SAMPLE_RATE, 80, causal=True, start=start)
    np.testing.assert_array_equal(judge.frames.windows(audio, SAMPLE_RATE, 80, start), windows)
    p = judge.probability(windows)
    assert p.dtype == np.float32 and p.shape == (80,) and ((p >= 0) & (p <= 1)).all()
    verdict = judge.judge(windows)
    assert verdict.dtype == bool and verdict.tolist() == (p >= 0.5).tolist()
    assert judge.judge_audio(audio, 80, start=start).tolist() == verdict.tolist()
    assert judge.reward(audio, 80, start=start) == int(verdict.sum())
    # batches of another size: the same up to float rounding
    np.testing.assert_allclose(judge.probability(windows[:7], batch=3), p[:7], rtol=0, atol=1e-6)
    assert judge.judge(windows[:0]).shape == (0,)


def test_judge_refuses_bad_audio_with_the_conversion(trained):
    judge = trained.judge
    n = 80 * 320
    with pytest.raises(SoundError, match=r"44100 Hz.*resample_poly\(audio, 160, 441\)"):
        judge.judge_audio(np.zeros(n, np.float32), 80, sample_rate=44100)
    with pytest.raises(SoundError, match=r"mono.*audio\.mean"):
        judge.judge_audio(np.zeros((n, 2), np.float32), 80)
    with pytest.raises(SoundError, match=r"integer PCM.*32768"):
        judge.judge_audio(np.zeros(n, np.int16), 80)
    with pytest.raises(SoundError, match="need 25600 samples"):
        judge.judge_audio(np.zeros(n - 1, np.float32), 80)


def test_judge_refuses_bad_windows(trained):
    judge = trained.judge
    with pytest.raises(SoundError, match=r"\[N, 64, 14\].*windows\[None\]"):
        judge.judge(np.zeros((64, 14), np.float32))
    with pytest.raises(SoundError, match=r"\[N, 64, 14\]"):
        judge.judge(np.zeros((3, 64, 13), np.float32))
    with pytest.raises(SoundError, match="numpy array"):
        judge.judge([[0.0]])  # type: ignore[arg-type]
    with pytest.raises(SoundError, match="NaN"):
        judge.judge(np.full((1, 64, 14), np.nan, np.float32))
    with pytest.raises(SoundError, match="network takes"):
        SawJudge(NIN(TINY), FrameSpec(context=0.06))


# ---- files -------------------------------------------------------------------------------
def test_save_load_round_trip_gives_identical_probabilities(tmp_path, trained, easy_strokes):
    pt = save_classifier(trained.judge, tmp_path)
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        "saw_classifier.json",
        "saw_classifier.pt",
    ]
    doc = json.loads(pt.with_suffix(".json").read_text())
    assert doc["sample_rate"] == SAMPLE_RATE and doc["architecture"]["channels"] == [8, 8, 8]
    assert doc["dataset"]["sha256"] == easy_strokes.sha256()
    assert doc["training"]["val_stroke_accuracy"] == trained.val_stroke_accuracy
    assert len(doc["training"]["history"]) == 3 and doc["spectrogram"]["n_mels"] == 64
    assert len(doc["normalisation"]["mean_db"]) == 64
    assert doc["frames"] == {"frame_dt": 0.02, "context": 0.04, "causal": True}
    state = torch.load(pt, weights_only=True)
    assert set(state) == set(trained.judge.model.state_dict())
    for path in (pt, pt.with_suffix(".json"), tmp_path):
        back = load_classifier(path)
        x = frame_windows(easy_strokes.audio[0], SAMPLE_RATE, 80)
        np.testing.assert_array_equal(back.probability(x), trained.judge.probability(x))
        assert back.threshold == trained.judge.threshold and back.path == pt
        assert back.info["dataset"] == doc["dataset"]


def _edit_json(js, **changes):
    doc = json.loads(js.read_text())
    for key, value in changes.items():
        node = doc
        *parents, last = key.split("__")
        for p in parents:
            node = node[p]
        node[last] = value
    js.write_text(json.dumps(doc))


def _resum(pt, js):
    import hashlib

    _edit_json(js, weights_sha256=hashlib.sha256(pt.read_bytes()).hexdigest())


def _damage(case, pt, js, tmp_path):
    """Damage the saved pair as ``case`` says; return the file the error must name."""
    if case == "missing pt":
        pt.unlink()
        return pt
    if case == "missing json":
        js.unlink()
        return js
    if case == "truncated pt":
        pt.write_bytes(pt.read_bytes()[:100])
        return pt
    if case == "flipped byte":
        raw = bytearray(pt.read_bytes())
        raw[len(raw) // 2] ^= 0xFF
        pt.write_bytes(bytes(raw))
        return pt
    if case == "corrupt pt, checksum updated":
        pt.write_bytes(b"PK\x03\x04" + b"\x00" * 200)
        _resum(pt, js)
        return pt
    if case == "json not JSON":
        js.write_text("{not json")
        return js
    if case == "json a list":
        js.write_text("[1, 2]")
        return js
    if case == "json other format":
        _edit_json(js, format="something-else")
        return js
    if case == "other sample rate":
        _edit_json(js, sample_rate=44100)
        return js
    if case == "other architecture name":
        _edit_json(js, architecture__name="ResNet")
        return js
    if case == "other channels in json":
        _edit_json(js, architecture__channels=[6, 6, 6])
        return pt
    if case == "weights of another network":
        other = save_classifier(SawJudge(NIN(NINConfig(channels=(6, 6, 6)))), tmp_path / "o")
        shutil.copyfile(other, pt)
        _resum(pt, js)
        return pt
    if case == "causal not a bool":
        _edit_json(js, frames__causal="yes")
        return js
    if case == "frames that do not fit":
        _edit_json(js, frames__context=0.06)
        return js
    if case == "unusable spectrogram":
        _edit_json(js, spectrogram__n_fft=3)
        return js
    if case == "normalisation edited":
        doc = json.loads(js.read_text())
        _edit_json(js, normalisation__mean_db=[v + 1 for v in doc["normalisation"]["mean_db"]])
        return js
    if case == "NaN weights":
        state = torch.load(pt, weights_only=True)
        state["blocks.0.0.weight"][0, 0, 0, 0] = float("nan")
        torch.save(state, pt)
        _resum(pt, js)
        return pt
    if case == "not a state_dict":
        torch.save([torch.zeros(2)], pt)
        _resum(pt, js)
        return pt
    raise AssertionError(case)


BAD_CASES = [
    "missing pt",
    "missing json",
    "truncated pt",
    "flipped byte",
    "corrupt pt, checksum updated",
    "json not JSON",
    "json a list",
    "json other format",
    "other sample rate",
    "other architecture name",
    "other channels in json",
    "weights of another network",
    "frames that do not fit",
    "causal not a bool",
    "unusable spectrogram",
    "normalisation edited",
    "NaN weights",
    "not a state_dict",
]


@pytest.mark.parametrize("case", BAD_CASES)
def test_bad_weights_files_give_one_error_naming_the_file(case, saved, tmp_path):
    pt, js = saved
    culprit = _damage(case, pt, js, tmp_path)
    with pytest.raises(SoundError) as err:
        load_classifier(pt)
    text = str(err.value)
    assert str(culprit) in text and "latr sound train" in text and "\n" not in text, text
    if case == "other sample rate":
        assert "44100 Hz" in text and "16000 Hz" in text
    if case in ("truncated pt", "flipped byte"):
        assert "SHA-256" in text


def test_default_weights_missing_says_they_are_the_packages(tmp_path, monkeypatch):
    monkeypatch.setattr(clf, "package_weights", lambda: tmp_path / "data" / "saw_classifier.pt")
    with pytest.raises(SoundError, match=r"package's own weights.*latr sound train") as err:
        load_classifier()
    assert str(tmp_path / "data" / "saw_classifier.pt") in str(err.value)


def test_install_checks_and_copies_both_files(saved, tmp_path):
    pt, js = saved
    dest = tmp_path / "pkg"
    dest.mkdir()
    target = install_classifier(pt, dest)
    assert target == dest / "saw_classifier.pt"
    assert target.read_bytes() == pt.read_bytes()
    assert (dest / "saw_classifier.json").read_bytes() == js.read_bytes()
    load_classifier(dest)
    js.write_text("{}")
    with pytest.raises(SoundError, match=str(js)):
        install_classifier(pt, tmp_path / "pkg2")
    assert not (tmp_path / "pkg2").exists()


# ---- latr sound train ----------------------------------------------------------------------
def test_cli_trains_from_demo_strokes_and_from_their_file(tmp_path):
    out = tmp_path / "run"
    args = ["sound", "train", "--epochs", "1", "--channels", "4,4,4", "--seed", "1"]
    res = runner.invoke(app, [*args, "--out", str(out), "--from-demo", "12"])
    assert res.exit_code == 0, res.output
    names = sorted(p.name for p in out.iterdir())
    assert names == [
        "report.md",
        "saw_classifier.json",
        "saw_classifier.pt",
        "strokes.npz",
        "training.png",
    ]
    report = (out / "report.md").read_text()
    assert "Demo data" in report and "90.7%" in report and "| 1 |" in report
    assert "accuracy per stroke" in report and "per frame" in report
    assert (out / "training.png").read_bytes()[:4] == b"\x89PNG"
    judge = load_classifier(out)
    doc = json.loads((out / "saw_classifier.json").read_text())
    strokes = StrokeDataset.load(out / "strokes.npz")
    assert len(strokes) == 12 and doc["dataset"]["sha256"] == strokes.sha256()
    assert doc["dataset"]["source"] == "demo" and judge.model.config.channels == (4, 4, 4)
    assert "val/stroke" in res.output and "ms per 80-frame stroke" in res.output

    again = tmp_path / "again"
    res = runner.invoke(app, [*args, "--out", str(again), "--data", str(out / "strokes.npz")])
    assert res.exit_code == 0, res.output
    redo = json.loads((again / "saw_classifier.json").read_text())
    assert redo["dataset"]["sha256"] == doc["dataset"]["sha256"]
    assert (again / "saw_classifier.pt").read_bytes() == (out / "saw_classifier.pt").read_bytes()
    assert "Demo data" in (again / "report.md").read_text()  # the file says where it came from
    assert not (again / "strokes.npz").exists()


def _one_class(path):
    StrokeDataset(
        tuple(np.zeros(3200, np.float32) for _ in range(6)), np.ones(6, np.int64), ("good",) * 6
    ).save(path)


def _too_few(path):
    StrokeDataset(
        tuple(np.zeros(3200, np.float32) for _ in range(3)), np.array([1, 1, 0]), ("a", "a", "b")
    ).save(path)


@pytest.mark.parametrize(
    ("make", "extra", "text"),
    [
        (None, [], "is missing"),
        (lambda p: p.write_bytes(b"\x00garbage" * 20), [], "not a readable .npz"),
        (lambda p: np.savez(p, x=np.zeros(3)), [], "lacks audio"),
        (_one_class, [], "all 6 strokes are labelled 1"),
        (_too_few, [], "too few strokes"),
        (_too_few, ["--from-demo", "12"], "one source of strokes"),
        (_too_few, ["--channels", "4,x,4"], "--channels"),
        (_too_few, ["--channels", "4,4"], "--channels"),
    ],
)
def test_cli_refuses_bad_data_with_one_line(tmp_path, make, extra, text):
    data = tmp_path / "strokes.npz"
    if make is not None:
        make(data)
    out = tmp_path / "out"
    res = runner.invoke(app, ["sound", "train", "--out", str(out), "--data", str(data), *extra])
    assert res.exit_code == 2, res.output
    lines = res.output.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: ") and text in lines[0], res.output
    assert not out.exists()


def test_cli_refuses_bad_sources_and_out(tmp_path):
    f = tmp_path / "f"
    f.write_text("x")
    for args, text in (
        (["--out", str(tmp_path / "o")], "one source of strokes"),
        (["--out", str(f), "--from-demo", "12"], "is an existing file"),
        (["--out", str(tmp_path / "o"), "--from-demo", "12", "--install"], "refuses demo"),
        (["--out", str(tmp_path / "o"), "--from-demo", "1"], "N >= 2"),
    ):
        res = runner.invoke(app, ["sound", "train", *args])
        assert res.exit_code == 2, res.output
        lines = res.output.strip().splitlines()
        assert len(lines) == 1 and text in lines[0], res.output
    assert sorted(p.name for p in tmp_path.iterdir()) == ["f"]


def test_cli_install_copies_the_weights_into_the_package_data(tmp_path, monkeypatch):
    pkg = tmp_path / "pkg" / "data"
    pkg.mkdir(parents=True)
    monkeypatch.setattr(clf, "package_weights", lambda: pkg / "saw_classifier.pt")
    data = demo_dataset(8, np.random.default_rng(2), duration=0.4)
    data = StrokeDataset(data.audio, data.labels, data.kinds, "recorder", data.start_samples)
    data.save(tmp_path / "strokes.npz")
    args = ["--epochs", "1", "--channels", "4,4,4", "--data", str(tmp_path / "strokes.npz")]
    res = runner.invoke(app, ["sound", "train", "--out", str(tmp_path / "run"), *args, "--install"])
    assert res.exit_code == 0, res.output
    assert sorted(p.name for p in pkg.iterdir()) == ["saw_classifier.json", "saw_classifier.pt"]
    assert (pkg / "saw_classifier.pt").read_bytes() == (
        tmp_path / "run/saw_classifier.pt"
    ).read_bytes()
    judge = load_classifier()
    assert judge.info["dataset"]["source"] == "recorder" and judge.path == pkg / "saw_classifier.pt"
    assert "Demo data" not in (tmp_path / "run" / "report.md").read_text()
