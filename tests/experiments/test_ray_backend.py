"""Sweeps on Ray: a small local Ray instance runs the same runs with the same results."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from latr.experiments.pendulum_results import PendulumSettings
from latr.experiments.pendulum_sweep import reproduce
from latr.experiments.runner import DQNSettings, read_episodes

pytest.importorskip("ray", reason="the Ray backend needs ray (pip install 'latr[ray]')")

TINY = replace(
    PendulumSettings(),
    episodes=6,
    seeds=1,
    irs=(math.inf,),
    latr=PendulumSettings().latr.with_params(window=1, interval=2),
    dqn=replace(DQNSettings(), net_arch=(16, 16), learning_starts=50),
)


def test_a_sweep_on_a_local_ray_instance_matches_the_process_pool(tmp_path) -> None:
    on_ray = reproduce(tmp_path / "ray", TINY, workers=2, show_progress=False, backend="ray")
    pooled = reproduce(tmp_path / "pool", TINY, workers=2, show_progress=False)
    for algo in ("dqn", "latr_irinf"):
        a = read_episodes(on_ray / "runs" / algo / "seed0")
        b = read_episodes(pooled / "runs" / algo / "seed0")
        for column in ("reward", "length", "success", "requested", "taught", "n_demo"):
            np.testing.assert_array_equal(a[column], b[column], err_msg=f"{algo} {column}")
    assert (on_ray / "fig3.png").is_file() and (on_ray / "table1.csv").is_file()
    # the same layout and settings: a sweep begun on Ray resumes in the process pool
    assert (on_ray / "settings.json").read_text() == (pooled / "settings.json").read_text()
    reproduce(on_ray, TINY, workers=1, show_progress=False)


def test_the_commands_name_the_backends(tmp_path) -> None:
    from typer.testing import CliRunner

    from latr.cli import app

    for command in ("hacksaw", "kanna"):
        res = CliRunner().invoke(
            app, ["reproduce", command, "--out", str(tmp_path / command), "--backend", "spark"]
        )
        assert res.exit_code == 2 and "valid: sb3, ray" in res.output
    res = CliRunner().invoke(
        app, ["reproduce", "kanna", "--out", str(tmp_path / "k"), "--address", "auto"]
    )
    assert res.exit_code == 2 and "--address is for --backend ray" in res.output
