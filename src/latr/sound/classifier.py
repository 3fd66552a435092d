"""The saw's reward classifier: a Network-in-Network judge of each frame's sound (paper IV-B).

The paper rewards a hacksaw stroke (80 learning frames) with the number of frames whose sound a
neural network, trained beforehand, judges close to the expert's; the network is NIN (Lin, Chen
& Yan, "Network In Network", 2013). :class:`NIN` is that structure sized for one frame's
spectrogram window (:func:`~latr.sound.spectrogram.frame_windows`, ``64 bands x 14 columns``
with the default :class:`FrameSpec`); :class:`SawJudge` applies it to windows or to a stroke's
audio; :func:`load_classifier` reads the weights and their description, checking both.

Architecture (default :class:`NINConfig`, ``c = channels = (16, 32, 32)``, shapes
``[batch, channels, bands, columns]``):

================================================  =======================  ==============
layer                                             output                   parameters
================================================  =======================  ==============
input: dB window, per band ``(x - mean) / std``   ``[B, 1, 64, 14]``       (buffers)
mlpconv 1: conv 5x3 (pad 2, 1) + ReLU,            ``[B, 16, 64, 14]``      256 + 2 x 272
two conv 1x1 + ReLU
max pool 2x2, dropout                             ``[B, 16, 32, 7]``
mlpconv 2: conv 5x3 (pad 2, 1) + ReLU,            ``[B, 32, 32, 7]``       7 712 + 2 x 1 056
two conv 1x1 + ReLU
max pool 2x2, dropout                             ``[B, 32, 16, 3]``
mlpconv 3: conv 3x3 (pad 1) + ReLU, conv 1x1 +    ``[B, 2, 16, 3]``        9 248 + 1 056 + 66
ReLU, conv 1x1 to one map per class (linear)
global average pooling: the class scores          ``[B, 2]``
================================================  =======================  ==============

There is no fully connected layer: as in NIN, the last mlpconv block makes one feature map per
class and their spatial means are the logits (softmax -> probabilities; class 1 = expert-like).
The 5x3 kernels span 5 mel bands and 3 columns (5 ms apart); two 2x2 poolings leave a 16 x 3
map whose cells each see 24 bands and the whole window (97 ms of audio). Unlike the Caffe model
of the NIN paper the class maps are not passed through a ReLU (that would clip the logits at
zero). Inputs are normalised
per mel band with the training windows' mean and standard deviation [dB], stored in the
weights as the buffers ``input_mean`` and ``input_std``.

Files: ``NAME.pt`` holds the ``state_dict`` (``torch.save``, read back with
``torch.load(weights_only=True)``: tensors only, never code); ``NAME.json`` beside it holds the
architecture, the frame and spectrogram parameters, the sample rate, the normalisation, the
decision threshold, the training summary, the data set's hash and the SHA-256 of the ``.pt``.
The package ships ``latr/data/saw_classifier.pt`` and ``.json``, written by
``latr sound train --install`` from strokes recorded in the hacksaw environment (the command
and its report: ``docs/results/hacksaw/classifier``).
"""

from __future__ import annotations

import hashlib
import io
import json
import os
import time
from dataclasses import asdict, dataclass, field, fields
from pathlib import Path
from typing import Any, cast

import numpy as np
import torch
import torch.nn.functional as F
from torch import nn

from latr.sound.audio import SAMPLE_RATE, SoundError, check_audio
from latr.sound.spectrogram import SpectrogramConfig, frame_layout, frame_windows

CLASSES = ("not expert-like", "expert-like")
"""Class names by index: the network's output 1 is the expert's sound."""

FORMAT = "latr-saw-classifier"
"""The ``format`` entry of a classifier's ``.json``."""

VERSION = 1
"""The ``version`` entry of a classifier's ``.json``."""

STEM = "saw_classifier"
"""File names of the weights: ``saw_classifier.pt`` and ``saw_classifier.json``."""

REGENERATE = (
    "`latr sound train --out DIR --from-env 240 --window-labels frame --install` regenerates "
    "them (saw_classifier.pt and .json)"
)
"""How to make new weights, for the errors of :func:`load_classifier`."""


def package_weights() -> Path:
    """Where the package's weights live: ``latr/data/saw_classifier.pt`` (json beside it)."""
    return Path(__file__).resolve().parent.parent / "data" / f"{STEM}.pt"


@dataclass(frozen=True)
class NINConfig:
    """Size of the :class:`NIN` (see the module docstring for its layers and shapes)."""

    channels: tuple[int, int, int] = (16, 32, 32)
    """Feature maps of the three mlpconv blocks (chosen: ~21k weights, a 80-frame stroke in ~10
    ms on one CPU core; the NIN paper's CIFAR model has 192 per block for 32 x 32 images)."""
    dropout: float = 0.5
    """Dropout after the first two blocks (NIN paper: 0.5)."""
    n_bands: int = 64
    """Rows of the input window (mel bands of :class:`SpectrogramConfig`)."""
    n_columns: int = 14
    """Columns of the input window (:func:`~latr.sound.spectrogram.frame_layout`)."""
    n_classes: int = 2
    """Output classes (:data:`CLASSES`)."""

    def __post_init__(self) -> None:
        ch = self.channels
        if not (
            isinstance(ch, tuple)
            and len(ch) == 3
            and all(isinstance(c, int) and not isinstance(c, bool) and c >= 1 for c in ch)
        ):
            raise SoundError(f"NINConfig.channels must be three ints >= 1, got {ch!r}")
        if not (isinstance(self.dropout, int | float) and 0.0 <= self.dropout < 1.0):
            raise SoundError(f"NINConfig.dropout must lie in [0, 1), got {self.dropout!r}")
        for name in ("n_bands", "n_columns"):
            v = getattr(self, name)
            if not (isinstance(v, int) and not isinstance(v, bool) and v >= 4):
                raise SoundError(
                    f"NINConfig.{name} must be an int >= 4 (two 2x2 poolings), got {v!r}"
                )
        if self.n_classes != len(CLASSES):
            raise SoundError(f"NINConfig.n_classes must be {len(CLASSES)}, got {self.n_classes!r}")


@dataclass(frozen=True)
class FrameSpec:
    """Which audio a frame is judged by: the arguments of ``frame_windows`` (paper IV-B)."""

    frame_dt: float = 0.02
    """Learning frame [s] (80 frames of 20 ms per 1.6 s stroke)."""
    context: float = 0.04
    """Audio read beside the frame [s]: a window of ``frame_dt + 2 context`` (100 ms)."""
    spectrogram: SpectrogramConfig = field(default_factory=SpectrogramConfig)
    """The spectrogram of the windows."""
    causal: bool = True
    """Windows that end at the frame's end (what a learner has heard when the frame ends, as
    the hacksaw environment judges) instead of windows centred on the frame."""

    def __post_init__(self) -> None:
        if not isinstance(self.spectrogram, SpectrogramConfig):
            raise SoundError("FrameSpec.spectrogram must be a SpectrogramConfig")
        if not isinstance(self.causal, bool):
            raise SoundError(f"FrameSpec.causal must be a bool, got {self.causal!r}")
        frame_layout(self.frame_dt, self.context, self.spectrogram)  # raises if it cannot fit

    @property
    def shape(self) -> tuple[int, int]:
        """``(bands, columns)`` of one window."""
        lay = frame_layout(self.frame_dt, self.context, self.spectrogram)
        return self.spectrogram.n_bands, lay.columns

    @property
    def frame_samples(self) -> int:
        """Samples per learning frame."""
        return frame_layout(self.frame_dt, self.context, self.spectrogram).frame

    def windows(
        self, audio: np.ndarray, sample_rate: int, n_frames: int, start: int = 0
    ) -> np.ndarray:
        """The windows ``float32 [n_frames, bands, columns]`` of the first ``n_frames`` frames.

        Args:
            audio: the recording ``[N]``.
            sample_rate: its rate [Hz] (checked).
            n_frames: frames to judge.
            start: sample where frame 0 starts (the recording's pre-roll before it).
        """
        return frame_windows(
            audio,
            sample_rate,
            n_frames,
            self.frame_dt,
            self.context,
            self.spectrogram,
            causal=self.causal,
            start=start,
        )


class NIN(nn.Module):
    """Network in Network for one frame's spectrogram window (module docstring: the layers).

    Args:
        config: the size.
        generator: draws the initial weights (He-uniform; biases 0); a fresh generator seeded
            0 if None (the global random state is never used).
    """

    input_mean: torch.Tensor
    input_std: torch.Tensor

    def __init__(self, config: NINConfig | None = None, generator: torch.Generator | None = None):
        super().__init__()
        self.config = c = config if config is not None else NINConfig()
        c1, c2, c3 = c.channels

        def conv(cin: int, cout: int, k: tuple[int, int]) -> nn.Conv2d:
            # built on the meta device: PyTorch's own initialisation would draw from the
            # global generator; reset_parameters draws from ours
            return nn.Conv2d(cin, cout, k, padding=(k[0] // 2, k[1] // 2), device="meta")

        self.blocks = nn.ModuleList(
            [
                nn.ModuleList([conv(1, c1, (5, 3)), conv(c1, c1, (1, 1)), conv(c1, c1, (1, 1))]),
                nn.ModuleList([conv(c1, c2, (5, 3)), conv(c2, c2, (1, 1)), conv(c2, c2, (1, 1))]),
                nn.ModuleList(
                    [conv(c2, c3, (3, 3)), conv(c3, c3, (1, 1)), conv(c3, c.n_classes, (1, 1))]
                ),
            ]
        )
        self.to_empty(device="cpu")
        self.register_buffer("input_mean", torch.zeros(c.n_bands))
        self.register_buffer("input_std", torch.ones(c.n_bands))
        self.reset_parameters(generator)

    def reset_parameters(self, generator: torch.Generator | None = None) -> None:
        """He-uniform weights (linear gain for the class maps), zero biases."""
        g = generator if generator is not None else torch.Generator().manual_seed(0)
        with torch.no_grad():
            layers = self._layers()
            for i, block in enumerate(layers):
                for j, layer in enumerate(block):
                    last = i == len(layers) - 1 and j == len(block) - 1
                    nn.init.kaiming_uniform_(
                        layer.weight, nonlinearity="linear" if last else "relu", generator=g
                    )
                    assert layer.bias is not None
                    layer.bias.zero_()

    def _layers(self) -> list[list[nn.Conv2d]]:
        """The convolutions, block by block."""
        return [[cast(nn.Conv2d, m) for m in cast(nn.ModuleList, b)] for b in self.blocks]

    def set_normalisation(self, mean: np.ndarray, std: np.ndarray) -> None:
        """Store the per-band input statistics ``[bands]`` [dB] (``std > 0``)."""
        m = torch.as_tensor(np.asarray(mean, dtype=np.float32))
        s = torch.as_tensor(np.asarray(std, dtype=np.float32))
        n = self.config.n_bands
        if m.shape != (n,) or s.shape != (n,) or not bool((s > 0).all()):
            raise SoundError(f"normalisation needs mean and std [{n}] with std > 0")
        self.input_mean.copy_(m)
        self.input_std.copy_(s)

    def forward(self, x: torch.Tensor, generator: torch.Generator | None = None) -> torch.Tensor:
        """Logits ``[B, 2]`` of dB windows ``[B, bands, columns]`` (or ``[B, 1, bands, columns]``).

        Args:
            x: spectrogram windows in dB (not normalised: the network does it).
            generator: draws the dropout masks in training mode (the global generator if
                None); unused in eval mode.
        """
        if x.ndim == 3:
            x = x[:, None]
        x = (x - self.input_mean[:, None]) / self.input_std[:, None]
        layers = self._layers()
        for i, block in enumerate(layers):
            for j, layer in enumerate(block):
                x = layer(x)
                if i < len(layers) - 1 or j < len(block) - 1:
                    x = F.relu(x)
            if i < len(layers) - 1:
                x = F.max_pool2d(x, 2)
                x = self._dropout(x, generator)
        return x.mean(dim=(2, 3))  # global average pooling of the class maps

    def _dropout(self, x: torch.Tensor, generator: torch.Generator | None) -> torch.Tensor:
        p = self.config.dropout
        if not self.training or p == 0.0:
            return x
        if generator is None:
            return F.dropout(x, p, training=True)
        keep = torch.rand(x.shape, generator=generator, dtype=x.dtype) >= p
        return x * keep / (1.0 - p)

    def n_parameters(self) -> int:
        """Trainable weights."""
        return sum(p.numel() for p in self.parameters())


class SawJudge:
    """Judges each frame of a saw stroke: expert-like sound or not (a ``FrameJudge``).

    Args:
        model: the trained network (used in eval mode).
        frames: how the windows are made from audio (must fit the network's input).
        threshold: probability of the expert class from which a frame counts as expert-like.
        info: what the weights' json says beyond the above (training summary, data set).
        path: the file the weights came from (None: made in memory).
    """

    def __init__(
        self,
        model: NIN,
        frames: FrameSpec | None = None,
        threshold: float = 0.5,
        info: dict[str, Any] | None = None,
        path: Path | None = None,
    ) -> None:
        self.model = model.eval()
        self.frames = frames if frames is not None else FrameSpec()
        shape = (model.config.n_bands, model.config.n_columns)
        if self.frames.shape != shape:
            raise SoundError(
                f"the frames' windows are {self.frames.shape} (bands, columns) but the network "
                f"takes {shape}"
            )
        if not (isinstance(threshold, int | float) and 0.0 < threshold < 1.0):
            raise SoundError(f"threshold must lie in (0, 1), got {threshold!r}")
        self.threshold = float(threshold)
        self.info = dict(info or {})
        self.path = path

    @property
    def window_shape(self) -> tuple[int, int]:
        """``(bands, columns)`` of the windows the judge takes."""
        return self.model.config.n_bands, self.model.config.n_columns

    def _check_windows(self, windows: object) -> np.ndarray:
        f, w = self.window_shape
        if not isinstance(windows, np.ndarray):
            raise SoundError(
                f"windows must be a numpy array [N, {f}, {w}] (frame_windows), got "
                f"{type(windows).__name__}"
            )
        if windows.ndim != 3 or windows.shape[1:] != (f, w):
            hint = "; one window: pass windows[None]" if windows.shape == (f, w) else ""
            raise SoundError(
                f"windows must have shape [N, {f}, {w}] (spectrogram.frame_windows with the "
                f"judge's FrameSpec), got {windows.shape}{hint}"
            )
        if windows.dtype.kind != "f":
            raise SoundError(f"windows must be float dB images, got dtype {windows.dtype}")
        if not np.isfinite(windows).all():
            raise SoundError("windows hold NaN or inf; spectrogram windows are finite dB values")
        return windows

    def probability(self, windows: np.ndarray, batch: int = 4096) -> np.ndarray:
        """Probability that each window is the expert's sound, ``float32 [N]``.

        Args:
            windows: ``[N, bands, columns]`` dB images (:meth:`FrameSpec.windows`).
            batch: windows per forward pass (bounds the memory of long inputs).
        """
        x = self._check_windows(windows)
        out = np.empty(x.shape[0], dtype=np.float32)
        with torch.inference_mode():
            for lo in range(0, x.shape[0], batch):
                chunk = torch.from_numpy(np.ascontiguousarray(x[lo : lo + batch], np.float32))
                out[lo : lo + batch] = torch.softmax(self.model(chunk), dim=1)[:, 1].numpy()
        return out

    def judge(self, windows: np.ndarray) -> np.ndarray:
        """Whether each window sounds expert-like, ``bool [N]`` (probability >= threshold)."""
        return self.probability(windows) >= self.threshold

    def probability_audio(
        self, audio: np.ndarray, n_frames: int, sample_rate: int = SAMPLE_RATE, start: int = 0
    ) -> np.ndarray:
        """:meth:`probability` of each of the first ``n_frames`` frames of a recording.

        Args:
            audio: the recording ``[N]`` (float full scale, mono).
            n_frames: frames to judge (80 per stroke).
            sample_rate: its rate [Hz], must be :data:`~latr.sound.audio.SAMPLE_RATE`.
            start: sample where frame 0 starts (a pre-roll before it, read by causal windows).

        Raises:
            SoundError: audio of another sample rate, not mono, not float, ... (the message of
                :func:`~latr.sound.audio.check_audio` says how to convert), or too short.
        """
        x = check_audio(audio, sample_rate, "audio for the saw judge")
        return self.probability(self.frames.windows(x, sample_rate, n_frames, start))

    def judge_audio(
        self, audio: np.ndarray, n_frames: int, sample_rate: int = SAMPLE_RATE, start: int = 0
    ) -> np.ndarray:
        """:meth:`judge` of each of the first ``n_frames`` frames of a recording, ``bool``."""
        return self.probability_audio(audio, n_frames, sample_rate, start) >= self.threshold

    def reward(
        self, audio: np.ndarray, n_frames: int, sample_rate: int = SAMPLE_RATE, start: int = 0
    ) -> int:
        """Frames judged expert-like (paper IV-B: the episode's reward, 0 to ``n_frames``)."""
        return int(self.judge_audio(audio, n_frames, sample_rate, start).sum())


# ---- files -------------------------------------------------------------------------------
def _paths(path: str | os.PathLike[str] | None) -> tuple[Path, Path]:
    """``(NAME.pt, NAME.json)`` for a path to either (or a folder holding saw_classifier.*)."""
    p = Path(path) if path is not None else package_weights()
    if p.is_dir():
        p = p / f"{STEM}.pt"
    if p.suffix == ".json":
        return p.with_suffix(".pt"), p
    return p, p.with_suffix(".json")


def _sha256(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def describe(judge: SawJudge, weights_sha256: str) -> dict[str, Any]:
    """The json document of a judge's weights (see the module docstring)."""
    m = judge.model
    return {
        "format": FORMAT,
        "version": VERSION,
        "weights_sha256": weights_sha256,
        "architecture": {
            "name": "NIN",
            **{k: v for k, v in asdict(m.config).items()},
            "classes": list(CLASSES),
            "parameters": m.n_parameters(),
        },
        "sample_rate": SAMPLE_RATE,
        "frames": {
            "frame_dt": judge.frames.frame_dt,
            "context": judge.frames.context,
            "causal": judge.frames.causal,
        },
        "spectrogram": asdict(judge.frames.spectrogram),
        "normalisation": {
            "per": "mel band, over the training windows [dB]",
            "mean_db": [round(float(v), 6) for v in m.input_mean.tolist()],
            "std_db": [round(float(v), 6) for v in m.input_std.tolist()],
        },
        "threshold": judge.threshold,
        **judge.info,
    }


def save_classifier(judge: SawJudge, folder: str | os.PathLike[str], stem: str = STEM) -> Path:
    """Write ``folder/stem.pt`` (the state_dict) and ``folder/stem.json``; returns the ``.pt``.

    Each file is written atomically; the ``.pt`` first, so that an interrupted save leaves a
    json whose checksum does not match (a clear error on loading), never a silent mix.
    """
    from latr.core.atomic import write_bytes_atomic

    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    buf = io.BytesIO()
    torch.save({k: v.detach().clone() for k, v in judge.model.state_dict().items()}, buf)
    data = buf.getvalue()
    pt, js = folder / f"{stem}.pt", folder / f"{stem}.json"
    write_bytes_atomic(pt, data)
    doc = describe(judge, _sha256(data))
    write_bytes_atomic(js, (json.dumps(doc, indent=1) + "\n").encode())
    return pt


class _Bad(Exception):
    """A problem with one of the two files (turned into a SoundError naming it)."""

    def __init__(self, path: Path, problem: str) -> None:
        super().__init__(problem)
        self.path, self.problem = path, problem


def _entry(doc: dict[str, Any], key: str, kind: type | tuple[type, ...], js: Path) -> Any:
    if key not in doc:
        raise _Bad(js, f"has no {key!r} entry")
    value = doc[key]
    if not isinstance(value, kind) or (isinstance(value, bool) and kind is not bool):
        raise _Bad(js, f"entry {key!r} is {value!r}, not a {getattr(kind, '__name__', kind)}")
    return value


def _read_description(js: Path) -> dict[str, Any]:
    try:
        doc = json.loads(js.read_bytes().decode("utf-8"))
    except OSError as err:
        raise _Bad(js, f"cannot be read ({err.strerror or err})") from err
    except (UnicodeDecodeError, ValueError, RecursionError) as err:
        raise _Bad(js, f"is not valid JSON ({str(err).splitlines()[0][:200]})") from err
    if not isinstance(doc, dict):
        raise _Bad(js, f"holds a JSON {type(doc).__name__}, not an object")
    if doc.get("format") != FORMAT or doc.get("version") != VERSION:
        raise _Bad(
            js,
            f"is not a saw classifier description (format {doc.get('format')!r} version "
            f"{doc.get('version')!r}; expected {FORMAT!r} version {VERSION})",
        )
    return doc


def _configs(doc: dict[str, Any], js: Path) -> tuple[NINConfig, FrameSpec, float]:
    rate = _entry(doc, "sample_rate", (int, float), js)
    if rate != SAMPLE_RATE:
        raise _Bad(
            js,
            f"describes a classifier of audio at {rate} Hz, but latr.sound works at "
            f"{SAMPLE_RATE} Hz",
        )
    arch = dict(_entry(doc, "architecture", dict, js))
    if arch.pop("name", None) != "NIN":
        raise _Bad(js, f"describes architecture {doc['architecture'].get('name')!r}, not 'NIN'")
    arch.pop("classes", None)
    arch.pop("parameters", None)
    names = {f.name for f in fields(NINConfig)}
    if set(arch) != names:
        raise _Bad(js, f"architecture entries {sorted(arch)} are not those of NIN {sorted(names)}")
    spec = _entry(doc, "spectrogram", dict, js)
    frames = _entry(doc, "frames", dict, js)
    try:
        if isinstance(arch["channels"], list):
            arch["channels"] = tuple(arch["channels"])
        net = NINConfig(**arch)
        if not isinstance(frames["causal"], bool):
            raise TypeError(f"frames.causal must be true or false, got {frames['causal']!r}")
        fs = FrameSpec(
            float(frames["frame_dt"]),
            float(frames["context"]),
            SpectrogramConfig(**spec),
            frames["causal"],
        )
    except (SoundError, TypeError, KeyError, ValueError) as err:
        raise _Bad(js, f"has unusable settings ({type(err).__name__}: {err})") from err
    if fs.shape != (net.n_bands, net.n_columns):
        raise _Bad(
            js,
            f"its frames make {fs.shape} windows (bands, columns) but its network takes "
            f"{(net.n_bands, net.n_columns)}",
        )
    threshold = _entry(doc, "threshold", (int, float), js)
    if not 0.0 < threshold < 1.0:
        raise _Bad(js, f"threshold {threshold!r} is not in (0, 1)")
    return net, fs, float(threshold)


def _read_weights(pt: Path, doc: dict[str, Any], js: Path, net: NINConfig) -> NIN:
    try:
        data = pt.read_bytes()
    except OSError as err:
        raise _Bad(pt, f"cannot be read ({err.strerror or err})") from err
    want = _entry(doc, "weights_sha256", str, js)
    got = _sha256(data)
    if got != want:
        raise _Bad(
            pt,
            f"does not match the SHA-256 recorded in {js.name} ({got[:12]}... against "
            f"{want[:12]}...): truncated, damaged or from another training",
        )
    try:
        state = torch.load(io.BytesIO(data), map_location="cpu", weights_only=True)
    except Exception as err:  # any failure to decode is a bad file
        text = str(err).strip().splitlines()
        raise _Bad(
            pt, f"is not a tensor file ({type(err).__name__}: {text[0][:200] if text else ''})"
        ) from err
    if not isinstance(state, dict) or not all(
        isinstance(k, str) and isinstance(v, torch.Tensor) for k, v in state.items()
    ):
        raise _Bad(pt, "does not hold a state_dict (names -> tensors)")
    model = NIN(net)
    try:
        model.load_state_dict(state, strict=True)
    except RuntimeError as err:
        first = str(err).strip().splitlines()
        detail = " ".join(line.strip() for line in first[:3])[:300]
        raise _Bad(
            pt, f"holds weights of another architecture than {js.name} says ({detail})"
        ) from err
    if not all(bool(torch.isfinite(v).all()) for v in model.state_dict().values()):
        raise _Bad(pt, "holds NaN or inf weights")
    if not bool((model.input_std > 0).all()):
        raise _Bad(pt, "holds a normalisation with std <= 0")
    norm = _entry(doc, "normalisation", dict, js)
    try:
        mean = np.asarray(norm["mean_db"], dtype=float)
        std = np.asarray(norm["std_db"], dtype=float)
    except (KeyError, TypeError, ValueError) as err:
        raise _Bad(js, f"normalisation entry is unusable ({type(err).__name__}: {err})") from err
    if (
        mean.shape != model.input_mean.shape
        or std.shape != model.input_std.shape
        or not np.allclose(mean, model.input_mean.numpy(), rtol=0, atol=1e-4)
        or not np.allclose(std, model.input_std.numpy(), rtol=0, atol=1e-4)
    ):
        raise _Bad(js, f"normalisation differs from the one stored in {pt.name}")
    return model


def load_classifier(path: str | os.PathLike[str] | None = None) -> SawJudge:
    """The judge stored in ``NAME.pt`` + ``NAME.json``, both checked.

    Args:
        path: the ``.pt`` or the ``.json`` (the other is beside it, same name), or a folder
            holding ``saw_classifier.pt``/``.json``; default the package's
            (:func:`package_weights`).

    Raises:
        SoundError: one message naming the file at fault, for a file missing or unreadable,
            truncated or damaged (checksum), not a classifier description, of another
            architecture or sample rate, or with unusable settings; it says that
            ``latr sound train`` regenerates the files.
    """
    pt, js = _paths(path)
    missing = [p for p in (pt, js) if not p.is_file()]
    if missing:
        shipped = (
            " (the package's own weights: a damaged install, or a checkout without them)"
            if pt == package_weights()
            else ""
        )
        raise SoundError(
            f"saw classifier file {' and '.join(str(p) for p in missing)} "
            f"{'is' if len(missing) == 1 else 'are'} missing{shipped}; {REGENERATE}"
        )
    try:
        doc = _read_description(js)
        net, frames, threshold = _configs(doc, js)
        model = _read_weights(pt, doc, js, net)
    except _Bad as bad:
        raise SoundError(f"saw classifier file {bad.path} {bad.problem}; {REGENERATE}") from None
    keys = ("training", "dataset")
    info = {k: doc[k] for k in keys if k in doc}
    return SawJudge(model, frames, threshold, info, pt)


def install_classifier(
    source: str | os.PathLike[str], dest: str | os.PathLike[str] | None = None
) -> Path:
    """Check the weights at ``source`` and copy ``.pt`` and ``.json`` to ``dest``.

    Args:
        source: the ``.pt``, the ``.json`` or their folder (see :func:`load_classifier`).
        dest: folder to copy into (default the package data, ``latr/data``), as
            ``saw_classifier.pt`` / ``.json``.

    Returns:
        The installed ``.pt``.
    """
    from latr.core.atomic import write_bytes_atomic

    load_classifier(source)  # refuses anything it could not load afterwards
    pt, js = _paths(source)
    folder = Path(dest) if dest is not None else package_weights().parent
    target = folder / f"{STEM}.pt"
    write_bytes_atomic(target, pt.read_bytes())
    write_bytes_atomic(folder / f"{STEM}.json", js.read_bytes())
    return target


def measure_cost(
    judge: SawJudge,
    audio: np.ndarray,
    n_frames: int,
    start: int = 0,
    repeats: int = 20,
    threads: int = 1,
) -> dict[str, float]:
    """Time the judge on one stroke (medians over ``repeats`` calls) [ms].

    Runs with ``threads`` PyTorch threads (restored afterwards): one judge per process, as in
    a sweep of environments, uses one.

    Returns:
        ``windows_ms`` (the stroke's spectrogram windows), ``network_ms`` (the network on the
        ``n_frames`` windows, one batch), ``stroke_ms`` (``judge_audio``: both), ``frame_ms``
        (``stroke_ms / n_frames``) and ``one_window_ms`` (the network on a single window, as a
        judge called frame by frame would pay).
    """

    def median_ms(fn: Any) -> float:
        fn()  # warm-up
        times = []
        for _ in range(repeats):
            t = time.perf_counter()
            fn()
            times.append(time.perf_counter() - t)
        return 1e3 * float(np.median(times))

    before = torch.get_num_threads()
    torch.set_num_threads(threads)
    try:
        return _cost(judge, audio, n_frames, start, median_ms)
    finally:
        torch.set_num_threads(before)


def _cost(
    judge: SawJudge, audio: np.ndarray, n_frames: int, start: int, median_ms: Any
) -> dict[str, float]:
    windows = judge.frames.windows(audio, SAMPLE_RATE, n_frames, start)
    stroke = median_ms(lambda: judge.judge_audio(audio, n_frames, start=start))
    return {
        "n_frames": float(n_frames),
        "windows_ms": median_ms(lambda: judge.frames.windows(audio, SAMPLE_RATE, n_frames, start)),
        "network_ms": median_ms(lambda: judge.probability(windows)),
        "stroke_ms": stroke,
        "frame_ms": stroke / n_frames,
        "one_window_ms": median_ms(lambda: judge.probability(windows[:1])),
        "threads": float(torch.get_num_threads()),
    }


__all__ = [
    "CLASSES",
    "NIN",
    "FrameSpec",
    "NINConfig",
    "SawJudge",
    "describe",
    "install_classifier",
    "load_classifier",
    "measure_cost",
    "package_weights",
    "save_classifier",
]
