"""``latr robot ...``: commands of the simulated integrated system (paper Section II)."""

from __future__ import annotations

import typer

app = typer.Typer(help="The simulated humanoid: pictures, traces, benchmarks, motor heat.")
