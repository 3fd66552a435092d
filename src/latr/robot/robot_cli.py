"""``latr robot ...``: commands of the simulated integrated system (paper Section II)."""

from __future__ import annotations

from typing import TYPE_CHECKING

import typer

if TYPE_CHECKING:
    from rich.console import Console

app = typer.Typer(help="The simulated humanoid: pictures, traces, benchmarks, motor heat.")


@app.command("thermal")
def thermal_cmd(
    strokes: int = typer.Option(500, help="Strokes in the session (4 s each by default)."),
    tool: str = typer.Option("saw", help="Stroke: saw or planer."),
    samples: int = typer.Option(40, help="Samples per stroke."),
    dt: float = typer.Option(0.1, help="Time between samples [s]."),
    out: str = typer.Option("docs/results/robot", help="Folder for thermal_<tool>.png/json/txt."),
    weights: str = typer.Option(
        "limits", help="Optimised objective: limits = sum (tau/tau_max)^2, heat = motor heating."
    ),
) -> None:
    """Motor heat over a session: plain IK vs torque distribution optimisation (paper II-A)."""
    import json
    from pathlib import Path

    from rich.console import Console
    from rich.progress import Progress
    from rich.table import Table

    from latr.robot import thermal
    from latr.robot.motion import MotionError

    if tool not in thermal.TOOLS:
        raise typer.BadParameter(f"unknown tool {tool!r}; valid tools: {list(thermal.TOOLS)}")
    if weights not in thermal.WEIGHTS:
        raise typer.BadParameter(f"unknown weights {weights!r}; valid: {list(thermal.WEIGHTS)}")
    console = Console()
    try:
        with Progress(console=console) as bar:
            ids = {v: bar.add_task(f"IK {v}", total=samples) for v in thermal.VARIANTS}

            def advance(variant: str, i: int) -> None:
                bar.update(ids[variant], completed=i + 1)

            result = thermal.compare_session(
                tool, strokes, samples, dt, progress=advance, weights=weights
            )
    except MotionError as err:
        console.print(f"[red]motion generation failed:[/red] {err}")
        raise typer.Exit(1) from err
    s = thermal.summary(result)
    peaks = s["peak_temperature"]
    table = Table(
        title=f"Peak motor temperature [°C], {strokes} {tool} strokes, {s['session_s']:.0f} s"
    )
    for col in ("joint", "tau_max [N m]", "plain IK", "optimised", "difference"):
        table.add_column(col, justify="right")
    order = sorted(result.joint_names, key=lambda n: -peaks["plain"][n])
    for name in order:
        j = result.joint_names.index(name)
        p, o = peaks["plain"][name], peaks["optimized"][name]
        table.add_row(name, f"{result.tau_max[j]:.0f}", f"{p:.1f}", f"{o:.1f}", f"{o - p:+.1f}")
    console.print(table)
    lines = [
        f"load cost sum (tau/tau_max)^2, stroke mean: plain {s['load_cost']['plain']:.4f}, "
        f"optimised {s['load_cost']['optimized']:.4f}",
        f"hottest joint: plain {s['hottest']['plain']}, optimised {s['hottest']['optimized']}",
        f"mean peak rise over joints (K): plain {s['mean_peak_rise']['plain']:.2f}, "
        f"optimised {s['mean_peak_rise']['optimized']:.2f}",
        f"largest hand residual (mm): plain {s['hand_error_mm']['plain']:.4f}, "
        f"optimised {s['hand_error_mm']['optimized']:.4f}",
    ]
    for line in lines:
        console.print(line)
    folder = Path(out)
    folder.mkdir(parents=True, exist_ok=True)
    stem = folder / (f"thermal_{tool}" + ("" if weights == "limits" else f"_{weights}"))
    thermal.plot_session(result, stem.with_suffix(".png"))
    stem.with_suffix(".json").write_text(json.dumps(s, indent=1) + "\n")
    with stem.with_suffix(".txt").open("w") as fh:
        fh.write(f"$ latr robot thermal --strokes {strokes} --tool {tool} --weights {weights}\n")
        Console(file=fh, width=100).print(table)
        fh.write("\n".join(lines) + "\n")
    console.print(f"wrote {stem}.png, .json, .txt")


@app.command("show")
def show_cmd(
    out: str = typer.Option("docs/results/robot/robot.png", help="PNG file to write."),
    width: int = typer.Option(640, help="Width of each view [px]."),
    height: int = typer.Option(480, help="Height of each view [px]."),
) -> None:
    """Render the humanoid holding the hacksaw at the workbench (offscreen, MUJOCO_GL=egl)."""
    from pathlib import Path

    from rich.console import Console

    from latr.robot import render

    console = Console()
    with console.status("rendering (offscreen)..."):
        path = render.show_robot(Path(out), width, height)
    console.print(f"wrote {path}")


@app.command("plot")
def plot_cmd(
    out: str = typer.Option("docs/results/robot/traces.png", help="PNG file to write."),
    stroke: float = typer.Option(0.10, help="Stroke length [m]."),
    duration: float = typer.Option(1.6, help="Push + pull time [s] (80 frames of 20 ms)."),
    press: float = typer.Option(16.0, help="Total heuristic press reaction F_def [N]."),
    pull: float = typer.Option(
        40.0, help="Extra cutting resistance along -x for the balance comparison [N]."
    ),
) -> None:
    """Force tracking and centre-of-pressure traces over one hacksaw stroke (F_def tracked).

    Runs the stroke three times: as planned with balance compensation, and with an extra
    cutting resistance ``--pull`` with the compensation on and off.
    """
    from pathlib import Path

    import numpy as np
    from rich.console import Console
    from rich.progress import Progress, TaskID
    from rich.table import Table

    from latr.robot import render

    console = Console()
    with console.status("generating the stroke (offline motion generation)..."):
        plan, source = render.stroke_motion(stroke, duration, press)
    console.print(f"stroke from {source}: {plan.qpos.shape[0]} samples, dt {plan.dt:.3f} s")
    runs = []
    variants = (
        (True, 0.0, "planned, balance on"),
        (True, pull, f"+{pull:.0f} N pull, balance on"),
        (False, pull, f"+{pull:.0f} N pull, balance off"),
    )
    frames = round(duration / 0.02)
    with Progress(console=console) as bar:
        for balance, extra, label in variants:
            task = bar.add_task(label, total=frames)

            def advance(k: int, task: TaskID = task) -> None:
                bar.update(task, completed=k + 1)

            runs.append(
                render.run_stroke(
                    plan, balance, label, extra_pull=extra, n_frames=frames, progress=advance
                )
            )
    table = Table(title="Stroke traces")
    cols = ("run", "fell", "mean |F-F_ref| z", "mean |F-F_ref| x", "min margin", "margin 2nd half")
    for col in cols:
        table.add_column(col, justify="right")
    for r in runs:
        err = np.abs(r.f_act - r.f_target)
        half = r.cop_margin[len(r.cop_margin) // 2 :]
        table.add_row(
            r.label,
            str(r.fallen),
            f"{err[:, :, 2].mean():.2f} N",
            f"{err[:, :, 0].mean():.2f} N",
            f"{1000 * r.cop_margin.min():.1f} mm",
            f"{1000 * half.mean():.1f} mm",
        )
    console.print(table)
    path = render.plot_traces(runs, Path(out), f"Hacksaw stroke ({source.split(' ')[0]})")
    console.print(f"wrote {path}")


@app.command("bench")
def bench_cmd(
    frames: int = typer.Option(200, help="Learning frames to time."),
    timestep: float = typer.Option(0.002, help="Physics/controller tick [s]."),
    frame_ticks: int = typer.Option(10, help="Ticks per learning frame."),
    tool: str = typer.Option(
        "none",
        help="none: controller + physics only; hacksaw: the hacksaw's learning frame split "
        "into physics + controller, cutting, sound, judge and the learner's update",
    ),
    reward: str = typer.Option(
        "oracle", help="With --tool hacksaw: the judge timed, oracle or classifier."
    ),
    classifier: str | None = typer.Option(
        None, help="With --tool hacksaw --reward classifier: weights (default the package's)."
    ),
    threads: int = typer.Option(1, min=1, help="With --tool hacksaw: PyTorch threads."),
) -> None:
    """Wall time of one learning frame and the real-time factor of the simulated robot."""
    from rich.console import Console
    from rich.progress import Progress
    from rich.table import Table

    from latr.robot import bench

    console = Console()
    if tool not in ("none", "hacksaw"):
        raise typer.BadParameter(f"--tool must be none or hacksaw, got {tool!r}")
    if tool == "hacksaw":
        _bench_hacksaw(console, frames, reward, classifier, threads)
        return
    with Progress(console=console, transient=True) as bar:
        task = bar.add_task("timing frames", total=frames)
        res = bench.benchmark(
            frames, timestep, frame_ticks, progress=lambda k: bar.update(task, completed=k + 1)
        )
    table = Table(title="latr robot bench (workbench scene, controller + physics)")
    table.add_column("quantity")
    table.add_column("value", justify="right")
    rows = (
        ("control rate", f"{res.control_hz:.0f} Hz"),
        ("learning rate", f"{res.learning_hz:.0f} Hz"),
        ("robot time per frame", f"{res.frame_robot_ms:.1f} ms"),
        ("wall time per frame (median)", f"{res.frame_wall_ms:.2f} ms"),
        ("wall time per frame (p90)", f"{res.frame_wall_p90_ms:.2f} ms"),
        ("of which bare physics (mj_step)", f"{res.physics_wall_ms:.2f} ms"),
        ("real-time factor", f"{res.real_time_factor:.1f}x"),
    )
    for name, value in rows:
        table.add_row(name, value)
    console.print(table)


def _bench_hacksaw(
    console: Console, frames: int, reward: str, classifier: str | None, threads: int
) -> None:
    from rich.progress import Progress
    from rich.table import Table

    from latr.envs.tools.hacksaw import HacksawError
    from latr.experiments.hacksaw_bench import bench_hacksaw, bench_rows

    if reward not in ("oracle", "classifier"):
        raise typer.BadParameter(f"--reward must be oracle or classifier, got {reward!r}")
    with Progress(console=console, transient=True) as bar:
        task = bar.add_task("timing hacksaw frames", total=None)
        try:
            res = bench_hacksaw(
                frames,
                reward,
                classifier,
                threads=threads,
                progress=lambda k, n: bar.update(task, completed=k, total=n),
            )
        except HacksawError as err:
            raise typer.BadParameter(str(err)) from err
    table = Table(
        title=f"latr robot bench --tool hacksaw (reward {reward}, {res.frames} frames, "
        f"{res.threads} PyTorch thread{'s' if res.threads > 1 else ''})"
    )
    table.add_column("part of a learning frame")
    table.add_column("ms per frame", justify="right")
    table.add_column("", justify="left")
    for name, ms, remark in bench_rows(res):
        table.add_row(name, f"{ms:.2f}", remark)
    console.print(table)
