"""``latr sound ...``: the saw's synthesised sound, its spectrograms and its classifier (IV-B).

``latr sound demo``    sound and spectrogram of each kind of scripted stroke
``latr sound train``   train the reward classifier (NIN) on recorded strokes, with a report
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, NoReturn

import typer

app = typer.Typer(
    help="Saw sound: synthesis from contact, spectrograms, the reward classifier.",
    no_args_is_help=True,
)


def _fail(message: str) -> NoReturn:
    typer.secho(f"error: {message}", fg=typer.colors.RED, err=True)
    raise typer.Exit(2)


@app.command("demo")
def demo_cmd(
    out: Annotated[Path, typer.Option(help="folder for <kind>.wav, <kind>.png, stats.json")],
    seed: Annotated[int, typer.Option(min=0, help="seed of the strokes and the synthesiser")] = 0,
    randomize: Annotated[
        bool, typer.Option(help="draw the synthesiser with SynthConfig.sample (else nominal)")
    ] = False,
    duration: Annotated[
        float, typer.Option(min=0.1, max=60.0, help="one reciprocation [s] (80 frames: 1.6)")
    ] = 1.6,
) -> None:
    """Sound of each kind of stroke (good, skating, binding, uneven): WAV files and spectrograms.

    The strokes are scripted (``latr.sound.demo``), not yet the humanoid's cutting model. All
    kinds are heard through one synthesiser (the nominal one, or one drawn with --randomize).
    """
    import json

    import numpy as np
    from rich.console import Console
    from rich.table import Table

    from latr.experiments.files import OutputError, check_writable_dir, write_text_atomic
    from latr.sound.audio import SAMPLE_RATE, write_wav
    from latr.sound.demo import KINDS, StrokeConfig, scripted_trace
    from latr.sound.spectrogram import (
        SpectrogramConfig,
        spectrogram,
        spectrogram_stats,
        write_spectrogram_png,
    )
    from latr.sound.synth import SynthConfig, synthesize

    try:
        check_writable_dir(out, "--out")
    except OutputError as err:
        _fail(str(err))
    out.mkdir(parents=True, exist_ok=True)
    rng = np.random.default_rng(seed)
    synth = SynthConfig.sample(rng) if randomize else SynthConfig()
    stroke = StrokeConfig(duration=duration)
    spec = SpectrogramConfig()
    table = Table(title=f"latr sound demo: {duration:g} s strokes at {SAMPLE_RATE} Hz, seed {seed}")
    columns = (
        "kind",
        "RMS [dBFS]",
        "centroid [Hz]",
        "<1k",
        "1-4k",
        ">4k",
        "flux [dB]",
        "slips",
        "stuck",
    )
    for col in columns:
        table.add_column(col, justify="right")
    stats: dict[str, dict[str, float | int | str]] = {}
    images = []
    for kind, info in KINDS.items():
        trace = scripted_trace(kind, rng, stroke)
        audio = synthesize(trace, synth, rng)
        image = spectrogram(audio, SAMPLE_RATE, spec)
        images.append(image)
        s = spectrogram_stats(image, spec)
        rms = float(np.sqrt(np.mean(audio.astype(np.float64) ** 2)))
        slips = int(np.sum(trace.stuck[:-1] & ~trace.stuck[1:]))
        stats[kind] = {
            "description": info.description,
            "rms_dbfs": 20.0 * np.log10(max(rms, 1e-12)),
            "peak": float(np.max(np.abs(audio))),
            "slips": slips,
            "stuck_share": float(trace.stuck.mean()),
            **s._asdict(),
        }
        write_wav(out / f"{kind}.wav", audio)
        table.add_row(
            kind,
            f"{stats[kind]['rms_dbfs']:.1f}",
            f"{s.centroid_hz:.0f}",
            f"{s.low:.2f}",
            f"{s.mid:.2f}",
            f"{s.high:.2f}",
            f"{s.flux_db:.2f}",
            str(slips),
            f"{trace.stuck.mean():.2f}",
        )
    top = max(float(i.max()) for i in images)
    for (kind, info), image in zip(KINDS.items(), images, strict=True):
        write_spectrogram_png(
            out / f"{kind}.png", image, spec, f"{kind}: {info.description}", (top - 80, top)
        )
    doc = {
        "seed": seed,
        "randomize": randomize,
        "duration_s": duration,
        "sample_rate": SAMPLE_RATE,
        "synth": synth.__dict__,
        "kinds": stats,
    }
    write_text_atomic(out / "stats.json", json.dumps(doc, indent=1) + "\n")
    console = Console()
    console.print(table)
    console.print(f"wrote {', '.join(f'{k}.wav/.png' for k in KINDS)} and stats.json to {out}")


@app.command("train")
def train_cmd(
    out: Annotated[
        Path, typer.Option(help="folder for saw_classifier.pt/.json, report.md, training.png")
    ],
    data: Annotated[
        Path | None,
        typer.Option(help="stroke data set (.npz of StrokeDataset.save / the stroke recorder)"),
    ] = None,
    from_demo: Annotated[
        int | None,
        typer.Option(
            "--from-demo",
            metavar="N",
            help="instead of --data: N demo strokes (latr.sound.demo, half good), demo only",
        ),
    ] = None,
    from_env: Annotated[
        int | None,
        typer.Option(
            "--from-env",
            metavar="N",
            help="instead of --data: record N strokes in the hacksaw environment (paper: 240; "
            "half expert, half light/hard/uneven), saved as OUT/strokes.npz",
        ),
    ] = None,
    epochs: Annotated[int, typer.Option(min=1, help="epochs (paper IV-B: 20)")] = 20,
    seed: Annotated[int, typer.Option(min=0, help="seed of the split, training (and demo)")] = 0,
    channels: Annotated[
        str, typer.Option(help="feature maps of the three mlpconv blocks, e.g. 16,32,32")
    ] = "16,32,32",
    batch_size: Annotated[int, typer.Option(min=1, help="windows per Adam step")] = 64,
    learning_rate: Annotated[float, typer.Option(min=1e-6, help="Adam's step size")] = 1e-3,
    stroke_threshold: Annotated[
        float,
        typer.Option(
            min=0.01, max=0.99, help="share of expert-like frames that makes an expert stroke"
        ),
    ] = 0.5,
    window_labels: Annotated[
        str,
        typer.Option(
            help="a window's label: clean (its stroke's, windows the cutting model contradicts "
            "left out), stroke (its stroke's) or frame (the cutting model's verdict); clean "
            "and frame need strokes recorded in the environment; auto: clean where they are"
        ),
    ] = "auto",
    threads: Annotated[int, typer.Option(min=1, help="PyTorch threads while training")] = 1,
    causal: Annotated[
        bool,
        typer.Option(
            "--causal/--centred",
            help="windows ending at the frame's end (as the hacksaw environment judges) or "
            "centred on it",
        ),
    ] = True,
    install: Annotated[
        bool, typer.Option(help="copy the weights into the package data (latr/data)")
    ] = False,
) -> None:
    """Train the saw's reward classifier (NIN, paper IV-B) on recorded strokes.

    The strokes are split 80/20 by stroke (stratified by kind); the network learns each
    frame's spectrogram window with its stroke's label (--window-labels), 20 epochs with
    augmentation; the report gives the validation accuracy per window and per stroke beside
    the paper's 90.7 %.
    --from-demo N trains on scripted demo strokes instead (to try the pipeline; never
    installed).
    """
    import numpy as np

    from latr.experiments.files import OutputError, check_writable_dir, write_text_atomic
    from latr.sound.audio import SoundError
    from latr.sound.classifier import (
        FrameSpec,
        NINConfig,
        install_classifier,
        measure_cost,
        save_classifier,
    )
    from latr.sound.dataset import StrokeDataset, demo_dataset, split_by_stroke
    from latr.sound.training import (
        PAPER_ACCURACY,
        EpochStats,
        TrainConfig,
        train_classifier,
        training_report,
        write_training_png,
    )

    try:
        check_writable_dir(out, "--out")
    except OutputError as err:
        _fail(str(err))
    if sum(x is not None for x in (data, from_demo, from_env)) != 1:
        _fail("give one source of strokes: --data FILE.npz, --from-env N or --from-demo N")
    if from_env is not None and from_env < 8:
        _fail(f"--from-env needs N >= 8 strokes, got {from_env}")
    if install and from_demo is not None:
        _fail(
            "--install refuses demo strokes: the package's weights must come from the "
            "environment's recorded strokes (--data)"
        )
    try:
        parts = tuple(int(c) for c in channels.split(","))
        network = NINConfig(channels=parts)  # type: ignore[arg-type]
    except ValueError as err:
        _fail(f"--channels must be three ints >= 1 separated by commas, got {channels!r} ({err})")
    frames = FrameSpec(causal=causal)
    try:
        config = TrainConfig(
            epochs=epochs,
            batch_size=batch_size,
            learning_rate=learning_rate,
            stroke_threshold=stroke_threshold,
            window_labels=window_labels,
            network=network,
            frames=frames,
            threads=threads,
        )
        if data is not None:
            dataset = StrokeDataset.load(data)
        elif from_env is not None:
            # the command layer may reach the environment; latr.sound itself never imports it
            from latr.envs.tools.hacksaw_data import record_dataset

            def recorded(kind: str, got: int, wanted: int) -> None:
                typer.echo(f"recorded {got}/{wanted} {kind} strokes")

            dataset, falls = record_dataset(from_env, seed, progress=recorded)
            if falls:
                typer.echo(f"{len(falls)} strokes made the robot fall and were left out")
            out.mkdir(parents=True, exist_ok=True)
            dataset.save(out / "strokes.npz")
        else:
            assert from_demo is not None
            if from_demo < 2:
                _fail(f"--from-demo needs N >= 2 strokes, got {from_demo}")
            dataset = demo_dataset(from_demo, np.random.default_rng(seed))
        split_by_stroke(dataset, config.val_fraction, np.random.default_rng(seed))  # early check
    except SoundError as err:
        _fail(str(err))

    counts = dataset.counts()
    typer.echo(
        f"{len(dataset)} strokes ({dataset.source or data}): {counts['labels']['1']} expert, "
        f"{counts['labels']['0']} not; kinds "
        + ", ".join(f"{k} {n}" for k, n in counts["kinds"].items())
    )

    def show(s: EpochStats) -> None:
        typer.echo(
            f"epoch {s.epoch:3d}  loss {s.train_loss:.4f}  train {s.train_accuracy:.3f}  "
            f"val loss {s.val_loss:.4f}  val/window {s.val_window_accuracy:.3f}  "
            f"val/frame {s.val_frame_accuracy:.3f}  "
            f"val/stroke {s.val_stroke_accuracy:.3f}  AUC {s.val_stroke_auc:.3f}  "
            f"r {s.val_reward_corr:.3f}  {s.seconds:.1f} s"
        )

    try:
        result = train_classifier(dataset, config, seed, progress=show)
    except SoundError as err:
        _fail(str(err))
    out.mkdir(parents=True, exist_ok=True)
    pt = save_classifier(result.judge, out)
    written = [pt.name, pt.with_suffix(".json").name]
    if from_demo is not None:
        dataset.save(out / "strokes.npz")
        written.append("strokes.npz")
    first = int(result.val_strokes[0])
    start = int(dataset.start_samples[first])
    n_frames = (dataset.audio[first].size - start) // frames.frame_samples
    cost = measure_cost(result.judge, dataset.audio[first], n_frames, start)
    report = training_report(result, dataset, config, cost, _command_line())
    write_text_atomic(out / "report.md", report + "\n")
    write_training_png(result.history, out / "training.png")
    written += ["report.md", "training.png"]
    typer.echo(
        f"validation: {result.val_window_accuracy:.1%} of windows, "
        f"{result.val_stroke_accuracy:.1%} of strokes (paper IV-B: {PAPER_ACCURACY:.1%} of "
        f"samples); judge: {cost['stroke_ms']:.1f} ms per {n_frames}-frame stroke, "
        f"{cost['frame_ms']:.3f} ms per frame"
    )
    typer.echo(f"wrote {', '.join(written)} to {out}")
    if install:
        try:
            target = install_classifier(pt)
        except (SoundError, OSError) as err:
            _fail(f"--install: {err}")
        typer.echo(f"installed {target} and {target.with_suffix('.json').name}")


def _command_line() -> str:
    """This invocation as a shell command, for the report."""
    import shlex
    import sys

    return "latr " + " ".join(shlex.quote(a) for a in sys.argv[1:])
