"""``latr``: the command-line interface."""

from __future__ import annotations

import typer

from latr.robot.cli import app as robot_app

app = typer.Typer(help="Learning with Active Teaching Request (LATR).", no_args_is_help=True)
app.add_typer(robot_app, name="robot")


def main() -> None:
    """Entry point of the ``latr`` script."""
    app()
