"""``latr robot ...``: commands of the simulated integrated system (paper Section II)."""

from __future__ import annotations

import typer

app = typer.Typer(help="The simulated humanoid: pictures, traces, benchmarks, motor heat.")


@app.command("thermal")
def thermal_cmd(
    strokes: int = typer.Option(500, help="Strokes in the session (4 s each by default)."),
    tool: str = typer.Option("saw", help="Stroke: saw or planer."),
    samples: int = typer.Option(40, help="Samples per stroke."),
    dt: float = typer.Option(0.1, help="Time between samples [s]."),
    out: str = typer.Option("docs/results/robot", help="Folder for thermal_<tool>.png/json/txt."),
) -> None:
    """Motor heat over a session: plain IK vs torque distribution optimisation (paper II-A)."""
    import json
    from pathlib import Path

    from rich.console import Console
    from rich.progress import Progress
    from rich.table import Table

    from latr.robot import thermal

    console = Console()
    with Progress(console=console) as bar:
        ids = {v: bar.add_task(f"IK {v}", total=samples) for v in thermal.VARIANTS}
        result = thermal.compare_session(
            tool, strokes, samples, dt, progress=lambda v, i: bar.update(ids[v], completed=i + 1)
        )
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
    stem = folder / f"thermal_{tool}"
    thermal.plot_session(result, stem.with_suffix(".png"))
    stem.with_suffix(".json").write_text(json.dumps(s, indent=1) + "\n")
    with stem.with_suffix(".txt").open("w") as fh:
        fh.write(f"$ latr robot thermal --strokes {strokes} --tool {tool}\n")
        Console(file=fh, width=100).print(table)
        fh.write("\n".join(lines) + "\n")
    console.print(f"wrote {stem}.png, .json, .txt")
