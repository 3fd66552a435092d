"""Recorded strokes for the saw classifier: the data set, its file, its split (paper IV-B).

The paper trains its sound classifier on 240 recorded sound samples of an expert sawing well
(positive examples) and on purpose badly (negative examples), 80 % for training and 20 % for
validation. Here a sample is one stroke's recording, a :class:`StrokeDataset` entry: its audio
(``float32 [N]`` at :data:`~latr.sound.audio.SAMPLE_RATE`), its label (1 = the expert's sound,
0 = not) and its kind (a name for how it was made: ``good``, ``skating``, ...; the split is
stratified by it).

A recording may begin with a pre-roll, the microphone before the stroke (``starts[i]`` samples):
frame 0 of stroke ``i`` starts there, and a causal window of the first frames reads the pre-roll
as the environment's do (``frame_windows(..., causal=True, start=...)``) instead of silence.

The strokes come from the tool environment's recorder; until it exists :func:`demo_dataset`
makes them from the scripted strokes of :mod:`latr.sound.demo`, each heard through its own
randomised synthesiser.

File (``.npz``, data only, read with ``allow_pickle=False``):

===============  =========  ========  ==============================================
key              dtype      shape     meaning
===============  =========  ========  ==============================================
``audio``        float32    ``[M]``   every stroke's samples, one after the other
``lengths``      int64      ``[S]``   samples of each stroke (sum ``M``)
``labels``       int64      ``[S]``   1 = expert-like, 0 = not
``kinds``        str        ``[S]``   kind of each stroke
``sample_rate``  int64      ``[]``    must be :data:`~latr.sound.audio.SAMPLE_RATE`
``source``       str        ``[]``    where the strokes come from (``demo``, ...)
``starts``       int64      ``[S]``   pre-roll samples of each stroke (optional, 0)
``frame_labels`` int8       ``[K]``   every stroke's per-frame labels, one after the
                                      other (optional, with ``frame_counts``)
``frame_counts`` int64      ``[S]``   per-frame labels of each stroke (sum ``K``)
===============  =========  ========  ==============================================

Per-frame labels, where the recorder knows them, say whether each frame of a stroke cut well
by the cutting model's own verdict (the environment's oracle): an expert stroke also has frames
that do not (its reversals), and a poor stroke frames that do. The training can use them to
leave such contradicted windows out (:class:`latr.sound.training.TrainConfig.window_labels`).
"""

from __future__ import annotations

import hashlib
import io
import math
import os
import zipfile
from collections import Counter
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from latr.sound.audio import SAMPLE_RATE, SoundError, check_audio, check_sample_rate

KEYS = ("audio", "lengths", "labels", "kinds", "sample_rate")
"""Keys a stroke data set file must hold (``source`` is optional)."""

FORMAT = "keys audio, lengths, labels, kinds, sample_rate (StrokeDataset.save, latr.sound.dataset)"
"""What a stroke data set file is, for error messages."""


@dataclass(frozen=True, eq=False)
class StrokeDataset:
    """Recorded strokes, each with its label and kind.

    Attributes:
        audio: one ``float32 [N_i]`` recording per stroke at
            :data:`~latr.sound.audio.SAMPLE_RATE`, full scale.
        labels: ``int64 [S]``, 1 = the expert's sound (positive), 0 = not.
        kinds: how each stroke was made (``good``, ``skating``, ...), ``S`` names.
        source: where the strokes come from (``demo`` for :func:`demo_dataset`).
        starts: ``int64 [S]``, the sample of each recording where its frame 0 starts (the
            pre-roll before it); zeros if None.
        frame_labels: per stroke, whether each of its frames cut well (``bool [T_i]``, frame
            ``j`` is the ``j``-th whole frame after the start), or None where not known.
    """

    audio: tuple[np.ndarray, ...]
    labels: np.ndarray
    kinds: tuple[str, ...]
    source: str = ""
    starts: np.ndarray | None = None
    frame_labels: tuple[np.ndarray, ...] | None = None

    def __post_init__(self) -> None:
        audio = tuple(
            np.ascontiguousarray(check_audio(a, SAMPLE_RATE, f"stroke {i}"), dtype=np.float32)
            for i, a in enumerate(self.audio)
        )
        labels = np.asarray(self.labels)
        if labels.ndim != 1 or labels.shape[0] != len(audio):
            raise SoundError(
                f"a stroke data set needs one label per stroke: {len(audio)} strokes, "
                f"labels of shape {labels.shape}"
            )
        if labels.size and labels.dtype.kind not in "iub":
            raise SoundError(f"stroke labels must be integers 0 or 1, got dtype {labels.dtype}")
        if labels.size and not np.isin(labels, (0, 1)).all():
            bad = sorted({int(v) for v in labels[~np.isin(labels, (0, 1))]})
            raise SoundError(f"stroke labels must be 0 (not expert) or 1 (expert), got {bad}")
        kinds = tuple(self.kinds)
        if len(kinds) != len(audio) or not all(isinstance(k, str) and k for k in kinds):
            raise SoundError(
                f"a stroke data set needs one non-empty kind name per stroke: {len(audio)} "
                f"strokes, {len(kinds)} kinds"
            )
        if not isinstance(self.source, str):
            raise SoundError(f"source must be a str, got {type(self.source).__name__}")
        starts = np.zeros(len(audio), np.int64) if self.starts is None else np.asarray(self.starts)
        if starts.shape != (len(audio),) or (starts.size and starts.dtype.kind not in "iu"):
            raise SoundError(
                f"a stroke data set needs one integer start per stroke: {len(audio)} strokes, "
                f"starts {starts.dtype} {starts.shape}"
            )
        sizes = np.array([a.size for a in audio], dtype=np.int64)
        outside = np.flatnonzero((starts < 0) | (starts >= np.maximum(sizes, 1)))
        if outside.size:
            i = int(outside[0])
            raise SoundError(
                f"stroke {i} starts at sample {int(starts[i])}, outside its {sizes[i]} samples"
            )
        frame_labels = None
        if self.frame_labels is not None:
            frame_labels = tuple(np.asarray(f) for f in self.frame_labels)
            if len(frame_labels) != len(audio):
                raise SoundError(
                    f"a stroke data set needs per-frame labels for every stroke or none: "
                    f"{len(audio)} strokes, {len(frame_labels)} label arrays"
                )
            for i, f in enumerate(frame_labels):
                if f.ndim != 1 or (f.size and not np.isin(f, (0, 1)).all()):
                    raise SoundError(
                        f"stroke {i}: per-frame labels must be 0/1 [frames], got {f.dtype} "
                        f"{f.shape}"
                    )
            frame_labels = tuple(f.astype(bool) for f in frame_labels)
            for f in frame_labels:
                f.setflags(write=False)
        object.__setattr__(self, "frame_labels", frame_labels)
        object.__setattr__(self, "audio", audio)
        object.__setattr__(self, "labels", labels.astype(np.int64))
        object.__setattr__(self, "kinds", kinds)
        object.__setattr__(self, "starts", starts.astype(np.int64))
        self.labels.setflags(write=False)
        self.start_samples.setflags(write=False)
        for a in audio:
            a.setflags(write=False)

    def __len__(self) -> int:
        return len(self.audio)

    @property
    def start_samples(self) -> np.ndarray:
        """``int64 [S]``: where each stroke's frame 0 starts in its recording."""
        assert self.starts is not None  # set by __post_init__
        return self.starts

    def counts(self) -> dict[str, dict[str, int]]:
        """Strokes per kind and per label: ``{"kinds": {kind: n}, "labels": {"0": n, "1": n}}``."""
        return {
            "kinds": dict(sorted(Counter(self.kinds).items())),
            "labels": {str(v): int(np.sum(self.labels == v)) for v in (0, 1)},
        }

    def subset(self, index: np.ndarray | list[int]) -> StrokeDataset:
        """The strokes at ``index``, in that order."""
        idx = [int(i) for i in index]
        return StrokeDataset(
            tuple(self.audio[i] for i in idx),
            self.labels[idx],
            tuple(self.kinds[i] for i in idx),
            self.source,
            self.start_samples[idx],
            None if self.frame_labels is None else tuple(self.frame_labels[i] for i in idx),
        )

    def sha256(self) -> str:
        """Hex SHA-256 of the content (not of a file's bytes, so that it survives re-saving).

        Hashed: ``latr-strokes-v1``, the sample rate, then per stroke its kind (UTF-8), label,
        start, length and samples (float32 little-endian), each field length-prefixed.
        """
        h = hashlib.sha256(b"latr-strokes-v1")
        h.update(np.int64(SAMPLE_RATE).tobytes())
        rows = zip(self.audio, self.labels, self.kinds, self.start_samples, strict=True)
        for a, label, kind, start in rows:
            name = kind.encode()
            h.update(np.int64(len(name)).tobytes() + name)
            h.update(np.int64(label).tobytes() + np.int64(start).tobytes())
            h.update(np.int64(a.size).tobytes() + a.astype("<f4").tobytes())
        if self.frame_labels is not None:  # data sets without them hash as before
            h.update(b"frame-labels")
            for f in self.frame_labels:
                h.update(np.int64(f.size).tobytes() + f.astype(np.uint8).tobytes())
        return h.hexdigest()

    def save(self, path: str | os.PathLike[str]) -> Path:
        """Write the data set as a compressed ``.npz`` (atomically; see the module docstring)."""
        from latr.core.atomic import write_bytes_atomic

        buf = io.BytesIO()
        extra: dict[str, Any] = {}
        if self.frame_labels is not None:
            extra["frame_labels"] = (
                np.concatenate(self.frame_labels).astype(np.int8)
                if self.frame_labels
                else np.zeros(0, np.int8)
            )
            extra["frame_counts"] = np.array([f.size for f in self.frame_labels], dtype=np.int64)
        np.savez_compressed(
            buf,
            **extra,
            audio=np.concatenate(self.audio) if self.audio else np.zeros(0, np.float32),
            lengths=np.array([a.size for a in self.audio], dtype=np.int64),
            labels=self.labels.astype(np.int64),
            kinds=np.array(self.kinds, dtype=str),
            sample_rate=np.int64(SAMPLE_RATE),
            source=np.array(self.source),
            starts=self.start_samples,
        )
        return write_bytes_atomic(path, buf.getvalue())

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> StrokeDataset:
        """Read a file written by :meth:`save` (or by the environment's stroke recorder).

        Raises:
            SoundError: naming the file: missing, unreadable, not an ``.npz``, keys missing,
                wrong dtypes or shapes, another sample rate, bad audio or labels.
        """
        path = Path(path)
        if not path.is_file():
            raise SoundError(f"stroke data set {path} is missing (or not a file)")
        try:
            with np.load(path, allow_pickle=False) as z:
                if not isinstance(z, np.lib.npyio.NpzFile):
                    raise ValueError("a single .npy array, not an .npz archive")
                arrays = {k: np.asarray(z[k]) for k in z.files}
        except (OSError, ValueError, EOFError, zipfile.BadZipFile, KeyError) as err:
            text = str(err).strip().splitlines()
            raise SoundError(
                f"stroke data set {path} is not a readable .npz file "
                f"({type(err).__name__}: {text[0][:200] if text else ''}); expected {FORMAT}"
            ) from err
        except Exception as err:  # zlib.error and the like: a damaged archive
            raise SoundError(
                f"stroke data set {path} is damaged ({type(err).__name__}); expected {FORMAT}"
            ) from err
        missing = [k for k in KEYS if k not in arrays]
        if missing:
            raise SoundError(
                f"stroke data set {path} lacks {', '.join(missing)} (it holds "
                f"{', '.join(sorted(arrays)) or 'nothing'}); expected {FORMAT}"
            )
        try:
            return cls._from_arrays(arrays)
        except SoundError as err:
            raise SoundError(f"stroke data set {path}: {err}") from err

    @classmethod
    def _from_arrays(cls, z: dict[str, np.ndarray]) -> StrokeDataset:
        rate = z["sample_rate"]
        if rate.shape != () or rate.dtype.kind not in "iuf":
            raise SoundError(f"sample_rate must be one number, got {rate.dtype} {rate.shape}")
        check_sample_rate(rate.item(), "the strokes")
        audio, lengths = z["audio"], z["lengths"]
        if audio.ndim != 1 or audio.dtype.kind != "f":
            raise SoundError(f"audio must be float samples [M], got {audio.dtype} {audio.shape}")
        if lengths.ndim != 1 or lengths.dtype.kind not in "iu" or (lengths < 1).any():
            raise SoundError(
                f"lengths must be positive integers [S], got {lengths.dtype} {lengths.shape}"
            )
        if int(lengths.sum()) != audio.size:
            raise SoundError(
                f"lengths add up to {int(lengths.sum())} samples but audio holds {audio.size}"
            )
        kinds = z["kinds"]
        if kinds.dtype.kind != "U" or kinds.shape != lengths.shape:
            raise SoundError(
                f"kinds must be one string per stroke [{lengths.size}], got {kinds.dtype} "
                f"{kinds.shape}"
            )
        source = z.get("source", np.array(""))
        if source.dtype.kind != "U" or source.shape != ():
            raise SoundError(f"source must be one string, got {source.dtype} {source.shape}")
        starts = z.get("starts", np.zeros(lengths.size, np.int64))
        bounds = np.concatenate([[0], np.cumsum(lengths)])
        pieces = tuple(audio[bounds[i] : bounds[i + 1]] for i in range(lengths.size))
        frame_labels = None
        if ("frame_labels" in z) != ("frame_counts" in z):
            raise SoundError("frame_labels and frame_counts come together (one is missing)")
        if "frame_labels" in z:
            flat, counts = z["frame_labels"], z["frame_counts"]
            if (
                flat.ndim != 1
                or flat.dtype.kind not in "iub"
                or counts.shape != lengths.shape
                or counts.dtype.kind not in "iu"
                or (counts < 0).any()
                or int(counts.sum()) != flat.size
            ):
                raise SoundError(
                    f"frame_labels {flat.dtype} {flat.shape} and frame_counts {counts.dtype} "
                    f"{counts.shape} do not match {lengths.size} strokes"
                )
            edges = np.concatenate([[0], np.cumsum(counts)])
            frame_labels = tuple(flat[edges[i] : edges[i + 1]] for i in range(counts.size))
        return cls(
            pieces, z["labels"], tuple(str(k) for k in kinds), str(source), starts, frame_labels
        )


def split_by_stroke(
    dataset: StrokeDataset, val_fraction: float, rng: np.random.Generator
) -> tuple[np.ndarray, np.ndarray]:
    """Split the strokes into training and validation, stratified by (label, kind).

    Whole strokes go to one side (the windows of one stroke never fall on both). Of the
    ``S`` strokes, ``round(val_fraction S)`` go to validation, shared among the (label, kind)
    groups in proportion to their sizes (largest remainders; ties to the first group in sorted
    order); within a group the strokes are drawn at random.

    Args:
        dataset: the strokes.
        val_fraction: share of strokes for validation, in (0, 1) (paper IV-B: 0.2).
        rng: draws which strokes of a group go to validation.

    Returns:
        ``(train, val)``: sorted ``int64`` stroke indices.

    Raises:
        SoundError: only one label in the data set, or too few strokes for both sides to
            hold both labels.
    """
    if not 0.0 < val_fraction < 1.0:
        raise SoundError(f"val_fraction must lie in (0, 1), got {val_fraction!r}")
    n = len(dataset)
    counts = dataset.counts()["labels"]
    if counts["0"] == 0 or counts["1"] == 0:
        only = "1 (expert)" if counts["1"] else "0 (not expert)"
        raise SoundError(
            f"all {n} strokes are labelled {only}; the classifier needs expert strokes (1) "
            "and poor strokes (0)"
        )
    groups: dict[tuple[int, str], list[int]] = {}
    for i, (label, kind) in enumerate(zip(dataset.labels.tolist(), dataset.kinds, strict=True)):
        groups.setdefault((int(label), kind), []).append(i)
    keys = sorted(groups)
    n_val = round(val_fraction * n)
    quota = {k: val_fraction * len(groups[k]) for k in keys}
    take = {k: int(np.floor(quota[k])) for k in keys}
    rest = n_val - sum(take.values())
    for k in sorted(keys, key=lambda k: -(quota[k] - take[k]))[: max(rest, 0)]:
        take[k] += 1
    val: list[int] = []
    for k in keys:
        members = groups[k]
        picked = rng.permutation(len(members))[: min(take[k], len(members))]
        val.extend(members[j] for j in picked)
    val_idx = np.array(sorted(val), dtype=np.int64)
    train_idx = np.setdiff1d(np.arange(n, dtype=np.int64), val_idx)
    for name, idx in (("training", train_idx), ("validation", val_idx)):
        labels = set(dataset.labels[idx].tolist())
        if labels != {0, 1}:
            raise SoundError(
                f"too few strokes for a {1 - val_fraction:.0%}/{val_fraction:.0%} split by "
                f"stroke: {n} strokes ({counts['1']} expert, {counts['0']} not) leave the "
                f"{name} side without {'expert' if 1 not in labels else 'poor'} strokes; "
                f"give at least {int(np.ceil(1 / val_fraction))} strokes of each label"
            )
    return train_idx, val_idx


DEMO_POSITIVE = ("good",)
"""Kinds of :data:`latr.sound.demo.KINDS` that are the expert's sound (label 1)."""


def demo_dataset(
    n_strokes: int,
    rng: np.random.Generator,
    duration: float = 1.6,
    poor: tuple[str, ...] = ("skating", "binding", "uneven"),
    randomize: bool = True,
    pre_roll: bool = True,
) -> StrokeDataset:
    """Strokes from :mod:`latr.sound.demo`: half ``good`` (label 1), half poor (label 0).

    The poor strokes take the ``poor`` kinds in turn (skating, binding, uneven, skating, ...).
    Each stroke is heard through its own synthesiser (:meth:`SynthConfig.sample`), as each
    recording of a real saw is another blade, board and microphone placement. A stand-in for
    the environment's recorded strokes (``source="demo"``).

    Args:
        n_strokes: strokes, >= 2.
        rng: the only source of randomness (strokes and synthesisers).
        duration: one reciprocation [s] (1.6: 80 frames of 20 ms).
        poor: the kinds of poor stroke, taken in turn (kinds of :data:`latr.sound.demo.KINDS`
            other than ``good``).
        randomize: a synthesiser drawn per stroke (else the nominal one for all: an easy
            data set, for tests).
        pre_roll: each recording begins with the room before the stroke (the synthesiser with
            no contact), as long as a causal window of the first frame reads (whole ticks,
            as the environment records); its ``starts`` say where the stroke begins.
    """
    from latr.sound.demo import KINDS, StrokeConfig, scripted_trace
    from latr.sound.spectrogram import frame_layout
    from latr.sound.synth import ContactTrace, SynthConfig, Synthesizer

    if isinstance(n_strokes, bool) or not isinstance(n_strokes, int) or n_strokes < 2:
        raise SoundError(f"a demo data set needs n_strokes >= 2, got {n_strokes!r}")
    valid = [k for k in KINDS if k not in DEMO_POSITIVE]
    if not poor or any(k not in valid for k in poor):
        raise SoundError(f"poor kinds must be some of {', '.join(valid)}, got {poor!r}")
    n_good = n_strokes // 2
    kinds = ["good"] * n_good + [poor[i % len(poor)] for i in range(n_strokes - n_good)]
    stroke = StrokeConfig(duration=duration)
    lay = frame_layout(0.02, 0.04, causal=True)  # the default windows of the classifier
    pre_ticks = math.ceil((lay.span - lay.frame) / (stroke.dt * SAMPLE_RATE)) if pre_roll else 0
    z = np.zeros(pre_ticks)
    quiet = ContactTrace(stroke.dt, z, z, z, z, z, np.zeros(pre_ticks, bool), stroke.tooth_pitch)
    audio, starts = [], []
    for kind in kinds:
        trace = scripted_trace(kind, rng, stroke)
        synth = Synthesizer(SynthConfig.sample(rng) if randomize else SynthConfig(), rng)
        pre = synth.process(quiet)
        audio.append(np.concatenate([pre, synth.process(trace)]))
        starts.append(pre.size)
    labels = np.array([int(k in DEMO_POSITIVE) for k in kinds], dtype=np.int64)
    return StrokeDataset(tuple(audio), labels, tuple(kinds), "demo", np.array(starts))
