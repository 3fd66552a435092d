"""Training the saw's reward classifier on recorded strokes (paper IV-B).

The paper: 240 sound samples (positive: the expert sawing well; negative: sawing poorly on
purpose), 80 % for training and 20 % for validation, 20 epochs "with the augmented data", 90.7 %
of the validation samples identified correctly. :func:`train_classifier` does the same with a
:class:`~latr.sound.dataset.StrokeDataset`:

- **Split by stroke** (:func:`~latr.sound.dataset.split_by_stroke`): 80 / 20, stratified by
  (label, kind); the windows of one stroke never fall on both sides (neighbouring windows
  overlap and share the stroke's blade, board and room, so a split by window would measure
  memory, not generalisation).
- **Examples are frames**: the network judges one frame's window (the reward counts frames),
  so each stroke gives its 80 windows. The paper labels whole samples (the expert sawing well
  or poorly on purpose); here a poor stroke has frames that cut and sound fine (an uneven
  stroke cuts well in places) and an expert stroke frames that do not (the blade at rest at
  its reversals, a stick at its start), so a window labelled with its stroke's label is often
  wrong. :attr:`TrainConfig.window_labels` says what a window's label is: ``"stroke"`` (its
  stroke's label, the paper's sample labels taken literally), ``"clean"`` (its stroke's
  label, but windows whose frame the recorder's per-frame label contradicts are left out of
  training, so the positives are the expert's frames that cut well and the negatives the
  poor strokes' frames that did not; the default where the data set has per-frame labels)
  or ``"frame"`` (the per-frame label itself). The accuracies reported: per window against
  its mode's label; per window against the per-frame label (where the data set has them: the
  verdict the reward should reproduce); per stroke (a stroke is judged expert when at least
  ``stroke_threshold`` of its frames are; the paper's measure, per sample); and the
  correlation over validation strokes between the frames judged expert-like (the reward) and
  the frames that cut well.
- **Augmentation** (:class:`AugmentConfig`), drawn anew every epoch: per stroke, on the audio
  before its spectrogram, a time shift against the frame grid (up to half a frame), a gain (a
  microphone nearer or farther) and, for some strokes, added white noise (another room); per
  window, on the image, a frequency mask and a time mask (SpecAugment, Park et al. 2019)
  filled with the band's training mean. The synthesiser already draws another blade, board
  and room for each recording (:meth:`~latr.sound.synth.SynthConfig.sample`).
- **Optimisation**: Adam on the cross-entropy of the window labels, 20 epochs, the model
  after the last epoch is kept (no choice of the best epoch on validation, which would bias
  the reported accuracy).
- **Seeding**: ``seed`` makes one ``numpy.random.Generator`` (split, audio augmentation) and
  one ``torch.Generator`` drawn from it (weights, batch order, masks, dropout); no global
  random state is used, so training twice with one seed gives the same weights (on one
  machine and thread count).
"""

from __future__ import annotations

import io
import os
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np
import torch
import torch.nn.functional as F

from latr.sound.audio import SAMPLE_RATE, SoundError
from latr.sound.classifier import NIN, FrameSpec, NINConfig, SawJudge
from latr.sound.dataset import StrokeDataset, split_by_stroke

PAPER_ACCURACY = 0.907
"""Validation accuracy of the paper's classifier, per sound sample (paper IV-B)."""


@dataclass(frozen=True)
class AugmentConfig:
    """Augmentation of the training strokes, drawn anew each epoch (0 turns a part off)."""

    shift: float = 0.01
    """Largest time shift of a stroke's audio against the frame grid [s], uniform in ``±``
    (half a 20 ms frame; audio shifted in from outside is the recording mirrored)."""
    gain_db: float = 6.0
    """Largest gain of a stroke's audio [dB], uniform in ``±`` (microphone 0.5x-2x as far;
    the ADC clips at full scale afterwards)."""
    noise_share: float = 0.5
    """Share of strokes that get white noise added [-]."""
    noise_dbfs: tuple[float, float] = (-80.0, -50.0)
    """RMS of the added noise [dBFS], uniform in dB (the synthesiser's room is -66 to -46)."""
    freq_mask: int = 8
    """Widest frequency mask [bands]: a run of bands set to their training mean."""
    time_mask: int = 3
    """Widest time mask [columns] (3 columns: 15 ms)."""
    mask_share: float = 0.5
    """Share of windows that get a frequency mask (and, independently, a time mask) [-]."""

    def __post_init__(self) -> None:
        lo, hi = self.noise_dbfs
        if not (
            self.shift >= 0
            and self.gain_db >= 0
            and 0 <= self.noise_share <= 1
            and 0 <= self.mask_share <= 1
            and lo <= hi <= 0
            and self.freq_mask >= 0
            and self.time_mask >= 0
        ):
            raise SoundError(f"AugmentConfig out of range: {self}")

    @classmethod
    def off(cls) -> AugmentConfig:
        """No augmentation."""
        return cls(0.0, 0.0, 0.0, (-80.0, -80.0), 0, 0, 0.0)


WINDOW_LABELS = ("auto", "stroke", "clean", "frame")
"""Values of :attr:`TrainConfig.window_labels`."""


@dataclass(frozen=True)
class TrainConfig:
    """Training of :func:`train_classifier` (paper IV-B where it says, else chosen)."""

    epochs: int = 20
    """Passes over the training windows (paper IV-B: 20)."""
    batch_size: int = 64
    """Windows per Adam step."""
    learning_rate: float = 1e-3
    """Adam's step size (its usual default)."""
    weight_decay: float = 0.0
    """Adam's L2 penalty (the NIN paper: dropout is its regulariser)."""
    val_fraction: float = 0.2
    """Share of strokes held out for validation (paper IV-B: 20 %)."""
    threshold: float = 0.5
    """Probability of the expert class from which a frame is judged expert-like."""
    stroke_threshold: float = 0.5
    """Share of a stroke's frames judged expert-like from which the stroke is (per-stroke
    accuracy only; the reward counts frames)."""
    window_labels: str = "auto"
    """What a training window's label is (module docstring): ``"stroke"``, ``"clean"`` or
    ``"frame"``; the last two need a data set with per-frame labels. ``"auto"``: ``"clean"``
    where the data set has per-frame labels, else ``"stroke"``."""
    network: NINConfig = field(default_factory=NINConfig)
    """The network's size."""
    frames: FrameSpec = field(default_factory=FrameSpec)
    """How a frame's window is made."""
    augment: AugmentConfig = field(default_factory=AugmentConfig)
    """Augmentation of the training strokes."""
    threads: int = 1
    """PyTorch threads while training (restored afterwards): small convolutions gain little
    from more, and one thread keeps the result independent of the machine's core count."""

    def __post_init__(self) -> None:
        for name in ("epochs", "batch_size", "threads"):
            v = getattr(self, name)
            if not (isinstance(v, int) and not isinstance(v, bool) and v >= 1):
                raise SoundError(f"TrainConfig.{name} must be an int >= 1, got {v!r}")
        if not self.learning_rate > 0 or not self.weight_decay >= 0:
            raise SoundError("TrainConfig.learning_rate must be > 0 and weight_decay >= 0")
        if self.window_labels not in WINDOW_LABELS:
            raise SoundError(
                f"TrainConfig.window_labels must be one of {', '.join(WINDOW_LABELS)}, got "
                f"{self.window_labels!r}"
            )
        for name in ("threshold", "stroke_threshold"):
            if not 0.0 < getattr(self, name) < 1.0:
                raise SoundError(f"TrainConfig.{name} must lie in (0, 1)")
        if self.frames.shape != (self.network.n_bands, self.network.n_columns):
            raise SoundError(
                f"the frames make {self.frames.shape} windows (bands, columns) but the network "
                f"takes {(self.network.n_bands, self.network.n_columns)}; set NINConfig's "
                "n_bands and n_columns to match"
            )


class EpochStats(NamedTuple):
    """One epoch of training.

    Attributes:
        epoch: 1-based.
        train_loss: mean cross-entropy over the epoch's (augmented, dropped-out) batches.
        train_accuracy: share of those windows classified right during the epoch.
        val_loss: cross-entropy on the validation windows that have a label in the mode (no
            augmentation, eval mode).
        val_window_accuracy: share of those windows judged right.
        val_stroke_accuracy: share of validation strokes judged right.
        val_stroke_auc: area under the ROC curve of the validation strokes ranked by their
            share of expert-like frames (no threshold: the chance that an expert stroke has
            more expert-like frames than a poor one).
        seconds: wall time of the epoch (augmentation, training, validation) [s].
        val_frame_accuracy: share of all validation windows judged as their per-frame label
            says (NaN without per-frame labels).
        val_reward_corr: Pearson correlation over validation strokes between the frames judged
            expert-like and the frames labelled good (NaN without per-frame labels).
    """

    epoch: int
    train_loss: float
    train_accuracy: float
    val_loss: float
    val_window_accuracy: float
    val_stroke_accuracy: float
    val_stroke_auc: float
    seconds: float
    val_frame_accuracy: float = float("nan")
    val_reward_corr: float = float("nan")


class TrainResult(NamedTuple):
    """What :func:`train_classifier` gives.

    Attributes:
        judge: the trained judge (its ``info`` holds ``training`` and ``dataset`` for the json).
        history: one :class:`EpochStats` per epoch.
        train_strokes: indices of the training strokes.
        val_strokes: indices of the validation strokes.
        val_window_accuracy: after the last epoch, per window.
        val_stroke_accuracy: after the last epoch, per stroke (the paper's measure).
        val_stroke_auc: after the last epoch (:attr:`EpochStats.val_stroke_auc`).
        val_stroke_share: per validation stroke, the share of its frames judged expert-like.
        seconds: the whole training [s].
        val_frame_accuracy: after the last epoch (:attr:`EpochStats.val_frame_accuracy`).
        val_reward_corr: after the last epoch (:attr:`EpochStats.val_reward_corr`).
        val_stroke_good: per validation stroke, the share of its frames labelled good (NaN
            without per-frame labels).
    """

    judge: SawJudge
    history: list[EpochStats]
    train_strokes: np.ndarray
    val_strokes: np.ndarray
    val_window_accuracy: float
    val_stroke_accuracy: float
    val_stroke_auc: float
    val_stroke_share: np.ndarray
    seconds: float
    val_frame_accuracy: float = float("nan")
    val_reward_corr: float = float("nan")
    val_stroke_good: np.ndarray | None = None


def _n_frames(dataset: StrokeDataset, frames: FrameSpec) -> np.ndarray:
    """Whole frames of each stroke after its start ``[S]``; none is an error."""
    sizes = np.array([a.size for a in dataset.audio], dtype=np.int64)
    n = (sizes - dataset.start_samples) // frames.frame_samples
    short = np.flatnonzero(n < 1)
    if short.size:
        i = int(short[0])
        raise SoundError(
            f"stroke {i} has {sizes[i] - dataset.start_samples[i]} samples after its start, "
            f"less than one frame ({frames.frame_samples} samples at {SAMPLE_RATE} Hz)"
        )
    return n


def augment_audio(audio: np.ndarray, aug: AugmentConfig, rng: np.random.Generator) -> np.ndarray:
    """One augmented copy of a stroke's audio ``[N]``: shifted, scaled, noisy, clipped at ±1."""
    n = audio.size
    x = audio.astype(np.float64)
    most = min(round(aug.shift * SAMPLE_RATE), n - 1)
    d = int(rng.integers(-most, most + 1)) if most > 0 else 0
    if d > 0:  # content moves earlier
        x = np.pad(x, (0, d), mode="reflect")[d:]
    elif d < 0:
        x = np.pad(x, (-d, 0), mode="reflect")[:n]
    if aug.gain_db > 0:
        x = x * 10.0 ** (rng.uniform(-aug.gain_db, aug.gain_db) / 20.0)
    if aug.noise_share > 0 and rng.random() < aug.noise_share:
        x = x + 10.0 ** (rng.uniform(*aug.noise_dbfs) / 20.0) * rng.standard_normal(n)
    return np.clip(x, -1.0, 1.0).astype(np.float32)


def _mask(
    x: torch.Tensor, fill: torch.Tensor, aug: AugmentConfig, gen: torch.Generator
) -> torch.Tensor:
    """Frequency and time masks on windows ``[B, F, W]``, filled with ``fill [F]`` [dB]."""
    b, f, w = x.shape
    out = x
    for axis, widest, size in ((1, aug.freq_mask, f), (2, aug.time_mask, w)):
        widest = min(widest, size)
        if widest < 1 or aug.mask_share <= 0:
            continue
        width = torch.randint(1, widest + 1, (b,), generator=gen)
        start = torch.floor(torch.rand(b, generator=gen) * (size - width + 1)).long()
        on = torch.rand(b, generator=gen) < aug.mask_share
        pos = torch.arange(size)[None, :]
        hit = (pos >= start[:, None]) & (pos < (start + width)[:, None]) & on[:, None]
        m = hit[:, :, None] if axis == 1 else hit[:, None, :]
        out = torch.where(m, fill[None, :, None], out)
    return out


def _windows(
    dataset: StrokeDataset,
    index: np.ndarray,
    n_frames: np.ndarray,
    frames: FrameSpec,
    aug: AugmentConfig | None = None,
    rng: np.random.Generator | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Windows ``[M, F, W]`` of the strokes at index, and per window ``[M]`` three labels.

    Returns:
        ``(windows, stroke_label, stroke, frame_label)``; the frame's label is the stroke's
        where the data set has no per-frame labels.
    """
    xs, ys, ss, fs = [], [], [], []
    for i in index.tolist():
        audio = dataset.audio[i]
        if aug is not None and rng is not None:
            audio = augment_audio(audio, aug, rng)
        w = frames.windows(audio, SAMPLE_RATE, int(n_frames[i]), int(dataset.start_samples[i]))
        xs.append(w)
        ys.append(np.full(w.shape[0], dataset.labels[i], dtype=np.int64))
        ss.append(np.full(w.shape[0], i, dtype=np.int64))
        if dataset.frame_labels is None:
            fs.append(ys[-1])
        else:
            fs.append(dataset.frame_labels[i][: w.shape[0]].astype(np.int64))
    return np.concatenate(xs), np.concatenate(ys), np.concatenate(ss), np.concatenate(fs)


def window_targets(
    stroke_label: np.ndarray, frame_label: np.ndarray, mode: str
) -> tuple[np.ndarray, np.ndarray]:
    """Each window's training label and whether it is used, in a :data:`WINDOW_LABELS` mode.

    Args:
        stroke_label: per window, its stroke's label ``[M]``.
        frame_label: per window, its frame's label ``[M]``.
        mode: ``"stroke"`` (the stroke's label, all windows), ``"clean"`` (the stroke's label,
            windows whose frame label disagrees left out) or ``"frame"`` (the frame's label).

    Returns:
        ``(label int64 [M], used bool [M])``.
    """
    if mode == "stroke":
        return stroke_label, np.ones(stroke_label.shape, dtype=bool)
    if mode == "clean":
        return stroke_label, stroke_label == frame_label
    if mode == "frame":
        return frame_label, np.ones(frame_label.shape, dtype=bool)
    raise SoundError(f"window labels must be one of {', '.join(WINDOW_LABELS)}, got {mode!r}")


def _check_frame_labels(dataset: StrokeDataset, n_frames: np.ndarray, mode: str) -> None:
    if mode == "stroke":
        return
    if dataset.frame_labels is None:
        raise SoundError(
            f"window_labels={mode!r} needs per-frame labels, which this data set "
            f"(source {dataset.source or 'unnamed'!r}) lacks; record it in the environment "
            "(latr sound train --from-env N) or train with window_labels='stroke'"
        )
    for i, f in enumerate(dataset.frame_labels):
        if f.size < n_frames[i]:
            raise SoundError(
                f"stroke {i} has {int(n_frames[i])} frames but {f.size} per-frame labels"
            )


def _pearson(a: np.ndarray, b: np.ndarray) -> float:
    if a.size < 2 or np.std(a) == 0 or np.std(b) == 0:
        return float("nan")
    return float(np.corrcoef(a, b)[0, 1])


def stroke_accuracy(
    expert: np.ndarray, labels: np.ndarray, strokes: np.ndarray, stroke_threshold: float
) -> tuple[float, np.ndarray, np.ndarray]:
    """Accuracy per stroke of per-frame judgements.

    Args:
        expert: per window, judged expert-like ``bool [M]``.
        labels: per window, its stroke's label ``[M]``.
        strokes: per window, its stroke's index ``[M]``.
        stroke_threshold: share of expert-like frames from which a stroke is judged expert.

    Returns:
        ``(accuracy, share, ids)``: the share of strokes judged right, and per stroke (sorted
        ids) the share of its frames judged expert-like.
    """
    ids, inverse = np.unique(strokes, return_inverse=True)
    share = np.bincount(inverse, weights=expert.astype(float)) / np.bincount(inverse)
    truth = np.zeros(ids.size, dtype=np.int64)
    truth[inverse] = labels
    right = (share >= stroke_threshold).astype(np.int64) == truth
    return float(right.mean()), share, ids


def ranking_auc(score: np.ndarray, truth: np.ndarray) -> float:
    """Area under the ROC curve: the chance that a positive outranks a negative (ties: 1/2).

    Args:
        score: per item ``[n]``.
        truth: per item, 1 (positive) or 0 ``[n]``; both must occur.
    """
    pos, neg = score[truth == 1], score[truth == 0]
    if pos.size == 0 or neg.size == 0:
        raise SoundError("an AUC needs positive and negative items")
    diff = pos[:, None] - neg[None, :]
    return float(np.mean((diff > 0) + 0.5 * (diff == 0)))


def train_classifier(
    dataset: StrokeDataset,
    config: TrainConfig | None = None,
    seed: int = 0,
    progress: Callable[[EpochStats], None] | None = None,
) -> TrainResult:
    """Train a :class:`~latr.sound.classifier.NIN` judge on recorded strokes (module docstring).

    Args:
        dataset: the strokes (both labels; enough for an 80/20 split by stroke).
        config: the training (default :class:`TrainConfig`: the paper's 20 epochs, 80/20).
        seed: the only source of randomness.
        progress: called after each epoch.

    Returns:
        The judge after the last epoch, the per-epoch history, the split and the validation
        accuracies.

    Raises:
        SoundError: one label only, too few strokes for the split, strokes shorter than a frame.
    """
    cfg = config if config is not None else TrainConfig()
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise SoundError(f"seed must be an int >= 0, got {seed!r}")
    threads = torch.get_num_threads()
    torch.set_num_threads(cfg.threads)
    try:
        return _train(dataset, cfg, seed, progress)
    finally:
        torch.set_num_threads(threads)


def _train(
    dataset: StrokeDataset,
    cfg: TrainConfig,
    seed: int,
    progress: Callable[[EpochStats], None] | None,
) -> TrainResult:
    t_start = time.perf_counter()
    rng = np.random.default_rng(seed)
    gen = torch.Generator().manual_seed(int(rng.integers(0, 2**63 - 1)))
    n_frames = _n_frames(dataset, cfg.frames)
    has_frames = dataset.frame_labels is not None
    mode = cfg.window_labels
    if mode == "auto":
        mode = "clean" if has_frames else "stroke"
    _check_frame_labels(dataset, n_frames, mode)
    train_idx, val_idx = split_by_stroke(dataset, cfg.val_fraction, rng)

    clean, _, _, _ = _windows(dataset, train_idx, n_frames, cfg.frames)
    mean = clean.mean(axis=(0, 2), dtype=np.float64)
    std = np.maximum(clean.std(axis=(0, 2), dtype=np.float64), 0.1)  # a band stuck at the floor
    del clean
    xv, yv, sv, fv = _windows(dataset, val_idx, n_frames, cfg.frames)
    tv, uv = window_targets(yv, fv, mode)
    xv_t, tv_t, uv_t = torch.from_numpy(xv), torch.from_numpy(tv), torch.from_numpy(uv)
    good_share = np.full(val_idx.size, np.nan)
    if has_frames:
        _, inv_v = np.unique(sv, return_inverse=True)
        good_share = np.bincount(inv_v, weights=fv.astype(float)) / np.bincount(inv_v)

    model = NIN(cfg.network, generator=gen)
    model.set_normalisation(mean, std)
    fill = model.input_mean.detach().clone()
    opt = torch.optim.Adam(model.parameters(), lr=cfg.learning_rate, weight_decay=cfg.weight_decay)
    judge = SawJudge(model, cfg.frames, cfg.threshold)
    history: list[EpochStats] = []
    share = np.zeros(0)
    for epoch in range(1, cfg.epochs + 1):
        t0 = time.perf_counter()
        x, ys, _, fs = _windows(dataset, train_idx, n_frames, cfg.frames, cfg.augment, rng)
        y, used = window_targets(ys, fs, mode)
        x_t, y_t = torch.from_numpy(x[used]), torch.from_numpy(y[used])
        del x
        order = torch.randperm(x_t.shape[0], generator=gen)
        model.train()
        loss_sum, right = 0.0, 0
        for lo in range(0, order.numel(), cfg.batch_size):
            b = order[lo : lo + cfg.batch_size]
            xb = _mask(x_t[b], fill, cfg.augment, gen)
            logits = model(xb, generator=gen)
            loss = F.cross_entropy(logits, y_t[b])
            opt.zero_grad(set_to_none=True)
            loss.backward()
            opt.step()
            loss_sum += float(loss.detach()) * b.numel()
            right += int((logits.argmax(dim=1) == y_t[b]).sum())
        model.eval()
        with torch.inference_mode():
            logits_v = torch.cat([model(xv_t[i : i + 4096]) for i in range(0, len(xv_t), 4096)])
            val_loss = float(F.cross_entropy(logits_v[uv_t], tv_t[uv_t]))
            p = torch.softmax(logits_v, dim=1)[:, 1].numpy()
        expert = p >= cfg.threshold
        acc_w = float(np.mean(expert[uv].astype(np.int64) == tv[uv]))
        acc_f = float(np.mean(expert.astype(np.int64) == fv)) if has_frames else float("nan")
        acc_s, share, ids = stroke_accuracy(expert, yv, sv, cfg.stroke_threshold)
        auc = ranking_auc(share, dataset.labels[ids])
        corr = _pearson(share, good_share) if has_frames else float("nan")
        stats = EpochStats(
            epoch,
            loss_sum / order.numel(),
            right / order.numel(),
            val_loss,
            acc_w,
            acc_s,
            auc,
            time.perf_counter() - t0,
            acc_f,
            corr,
        )
        history.append(stats)
        if progress is not None:
            progress(stats)
    model.eval()
    seconds = time.perf_counter() - t_start
    last = history[-1]
    judge.info = {
        "training": {
            "seed": seed,
            "config": _jsonable(asdict(cfg)),
            "window_labels": mode,
            "train_strokes": train_idx.tolist(),
            "val_strokes": val_idx.tolist(),
            "val_window_accuracy": last.val_window_accuracy,
            "val_stroke_accuracy": last.val_stroke_accuracy,
            "val_stroke_auc": last.val_stroke_auc,
            "val_frame_accuracy": last.val_frame_accuracy,
            "val_reward_corr": last.val_reward_corr,
            "paper_val_accuracy": PAPER_ACCURACY,
            "seconds": seconds,
            "torch": torch.__version__,
            "history": [_jsonable(s._asdict()) for s in history],
        },
        "dataset": {
            "sha256": dataset.sha256(),
            "source": dataset.source,
            "strokes": len(dataset),
            **dataset.counts(),
        },
    }
    return TrainResult(
        judge,
        history,
        train_idx,
        val_idx,
        last.val_window_accuracy,
        last.val_stroke_accuracy,
        last.val_stroke_auc,
        share,
        seconds,
        last.val_frame_accuracy,
        last.val_reward_corr,
        good_share if has_frames else None,
    )


def _jsonable(obj: Any) -> Any:
    if isinstance(obj, dict):
        return {str(k): _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, float) and not np.isfinite(obj):
        return None  # strict JSON has no NaN
    return obj


# ---- report ------------------------------------------------------------------------------
def write_training_png(history: list[EpochStats], path: str | os.PathLike[str]) -> Path:
    """Loss and accuracy per epoch (training and validation) into a PNG, atomically."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    from latr.core.atomic import write_bytes_atomic

    ep = [s.epoch for s in history]
    fig = Figure(figsize=(9.0, 3.6), dpi=100)
    FigureCanvasAgg(fig)
    ax1, ax2 = fig.subplots(1, 2)
    ax1.plot(ep, [s.train_loss for s in history], "o-", label="training (augmented)")
    ax1.plot(ep, [s.val_loss for s in history], "s-", label="validation")
    ax1.set(xlabel="epoch", ylabel="cross-entropy", title="loss per window")
    ax2.plot(ep, [s.train_accuracy for s in history], "o-", label="training windows (augmented)")
    ax2.plot(ep, [s.val_window_accuracy for s in history], "s-", label="validation windows")
    ax2.plot(ep, [s.val_stroke_accuracy for s in history], "^-", label="validation strokes")
    ax2.plot(ep, [s.val_stroke_auc for s in history], "v:", label="validation stroke AUC")
    if np.isfinite(history[-1].val_frame_accuracy):
        ax2.plot(
            ep, [s.val_frame_accuracy for s in history], "d-", label="validation windows (frame)"
        )
        ax2.plot(ep, [s.val_reward_corr for s in history], "x--", label="validation reward corr.")
    ax2.axhline(PAPER_ACCURACY, color="k", ls="--", lw=1, label="paper IV-B (per sample)")
    ax2.set(xlabel="epoch", ylabel="accuracy", title="accuracy", ylim=(0.0, 1.02))
    for ax in (ax1, ax2):
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png")
    return write_bytes_atomic(path, buf.getvalue())


def training_report(
    result: TrainResult,
    dataset: StrokeDataset,
    config: TrainConfig,
    cost: dict[str, float] | None = None,
    command: str = "",
) -> str:
    """The Markdown report of a training: data, network, per-epoch table, accuracies, cost."""
    j = result.judge
    train_info = j.info.get("training", {})
    counts = dataset.counts()
    lines = ["# Saw sound classifier: training report", ""]
    if command:
        lines += [f"Command: `{command}`", ""]
    if dataset.source == "demo":
        lines += [
            "> **Demo data.** These strokes are the scripted strokes of `latr.sound.demo` (good ="
            " expert; skating, binding, uneven = poor), each through its own randomised "
            "synthesiser, not the environment's recorded strokes. The weights are for trying "
            "the pipeline, not for the hacksaw's reward.",
            "",
        ]
    val = dataset.subset(result.val_strokes).counts()
    lines += [
        "## Data",
        "",
        f"- source: `{dataset.source or 'unnamed'}`, {len(dataset)} strokes, SHA-256 "
        f"`{dataset.sha256()[:16]}...`",
        f"- labels: {counts['labels']['1']} expert (1), {counts['labels']['0']} not (0); kinds: "
        + ", ".join(f"{k} {n}" for k, n in counts["kinds"].items()),
        f"- split by stroke (stratified by label and kind): {len(result.train_strokes)} "
        f"training, {len(result.val_strokes)} validation ("
        + ", ".join(f"{k} {n}" for k, n in val["kinds"].items())
        + ")",
        f"- examples: every frame's window ({j.frames.frame_dt * 1e3:g} ms frame, "
        f"{(j.frames.frame_dt + 2 * j.frames.context) * 1e3:g} ms of audio "
        + ("ending at the frame's end (causal)" if j.frames.causal else "centred on the frame")
        + f", a {j.window_shape[0]} x {j.window_shape[1]} image), labelled "
        + _labels_text(train_info.get("window_labels", config.window_labels)),
        "",
        "## Network and training",
        "",
        f"- NIN, channels {list(j.model.config.channels)}, dropout {j.model.config.dropout}, "
        f"{j.model.n_parameters()} weights; per-band input normalisation",
        f"- Adam, learning rate {config.learning_rate:g}, batch {config.batch_size}, "
        f"{config.epochs} epochs, seed {train_info.get('seed', '?')}; "
        f"{result.seconds:.1f} s in all, {np.mean([s.seconds for s in result.history]):.2f} s "
        f"per epoch ({config.threads} thread{'s' if config.threads > 1 else ''})",
        f"- augmentation: {_augment_text(config.augment)}",
        "",
        "## Per epoch",
        "",
        "| epoch | train loss | train acc. (augmented) | val. loss | val. acc. per window "
        "| val. acc. per window (frame label) | val. acc. per stroke | val. stroke AUC "
        "| val. reward corr. | s |",
        "|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for s in result.history:
        lines.append(
            f"| {s.epoch} | {s.train_loss:.4f} | {s.train_accuracy:.3f} | {s.val_loss:.4f} | "
            f"{s.val_window_accuracy:.3f} | {_num(s.val_frame_accuracy, '.3f')} | "
            f"{s.val_stroke_accuracy:.3f} | {s.val_stroke_auc:.3f} | "
            f"{_num(s.val_reward_corr, '.3f')} | {s.seconds:.2f} |"
        )
    lines += [
        "",
        "## Validation after the last epoch",
        "",
        "| measure | this training | paper IV-B |",
        "|---|---:|---:|",
        f"| accuracy per window (label: {train_info.get('window_labels', '?')}) | "
        f"{result.val_window_accuracy:.1%} | — |",
        f"| accuracy per window against the per-frame label (the cutting model's verdict) | "
        f"{_num(result.val_frame_accuracy, '.1%')} | — |",
        f"| accuracy per stroke (share of frames judged expert-like >= "
        f"{config.stroke_threshold:g}) | {result.val_stroke_accuracy:.1%} | "
        f"{PAPER_ACCURACY:.1%} (per sample) |",
        f"| stroke AUC (expert strokes ranked by their share of expert-like frames) | "
        f"{result.val_stroke_auc:.3f} | — |",
        f"| correlation over strokes: frames judged expert-like (the reward) vs frames that "
        f"cut well | {_num(result.val_reward_corr, '.3f')} | — |",
        "",
        "The paper classifies whole sound samples; here the network judges frames (the reward "
        "counts them) and a stroke is judged by its frames, so the per-stroke row is the one "
        "to set beside the paper's.",
        "",
        "Share of frames judged expert-like, per kind of validation stroke (the reward of a "
        "stroke is this share times its frames):",
        "",
        "| kind | label | strokes | mean | min | max | frames that cut well (mean) |",
        "|---|---:|---:|---:|---:|---:|---:|",
    ]
    good = result.val_stroke_good
    kinds = np.array(dataset.kinds)[result.val_strokes]
    labels = dataset.labels[result.val_strokes]
    for kind in sorted(set(kinds.tolist()), key=lambda k: (-int(labels[kinds == k][0]), k)):
        sel = kinds == kind
        sh = result.val_stroke_share[sel]
        lines.append(
            f"| {kind} | {int(labels[sel][0])} | {int(sel.sum())} | {sh.mean():.2f} | "
            f"{sh.min():.2f} | {sh.max():.2f} | "
            f"{'—' if good is None else format(float(good[sel].mean()), '.2f')} |"
        )
    lines.append("")
    if cost:
        lines += [
            "## Cost of the judge",
            "",
            f"One stroke of {int(cost['n_frames'])} frames, median of repeated calls, "
            f"{int(cost['threads'])} PyTorch thread(s):",
            "",
            "| step | ms |",
            "|---|---:|",
            f"| spectrogram windows of the stroke | {cost['windows_ms']:.2f} |",
            f"| network on the stroke's windows (one batch) | {cost['network_ms']:.2f} |",
            f"| `judge_audio` (both) | {cost['stroke_ms']:.2f} |",
            f"| per frame (`judge_audio` / frames) | {cost['frame_ms']:.3f} |",
            f"| network on one window (a frame-by-frame call) | {cost['one_window_ms']:.2f} |",
            "",
        ]
    return "\n".join(lines)


def _num(x: float, fmt: str) -> str:
    return format(x, fmt) if np.isfinite(x) else "—"


def _labels_text(mode: str) -> str:
    if mode == "stroke":
        return "with its stroke's label"
    if mode == "frame":
        return "with its frame's label (the cutting model's verdict)"
    return (
        "with its stroke's label; for training, windows whose frame the cutting model judges "
        "the other way (an expert's frame that did not cut well, a poor stroke's frame that "
        "did) are left out"
    )


def _augment_text(a: AugmentConfig) -> str:
    parts = []
    if a.shift > 0:
        parts.append(f"time shift ±{a.shift * 1e3:g} ms")
    if a.gain_db > 0:
        parts.append(f"gain ±{a.gain_db:g} dB")
    if a.noise_share > 0:
        parts.append(
            f"white noise {a.noise_dbfs[0]:g} to {a.noise_dbfs[1]:g} dBFS on "
            f"{a.noise_share:.0%} of strokes"
        )
    if a.mask_share > 0 and (a.freq_mask or a.time_mask):
        parts.append(
            f"frequency mask <= {a.freq_mask} bands and time mask <= {a.time_mask} columns, "
            f"each on {a.mask_share:.0%} of windows"
        )
    return ", ".join(parts) + " (drawn anew each epoch)" if parts else "none"
