"""Speed of the simulated robot: wall time of one learning frame and the real-time factor.

One learning frame is ``frame_ticks`` controller ticks of ``timestep`` each (20 ms of robot
time by default). The real-time factor is robot time / wall time; above 1 the learner trains
faster than the real robot would run.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import replace
from typing import NamedTuple

import mujoco
import numpy as np

from latr.robot.sim import SimConfig, ToolSim


class BenchResult(NamedTuple):
    """Timing of the frame simulator.

    Attributes:
        frames: frames timed.
        frame_robot_ms: robot time per frame [ms].
        frame_wall_ms: median wall time per frame, controller + physics [ms].
        frame_wall_p90_ms: 90th percentile of the wall time per frame [ms].
        physics_wall_ms: wall time of the same number of bare ``mj_step`` calls [ms].
        real_time_factor: ``frame_robot_ms / frame_wall_ms``.
        control_hz: controller (tick) rate [Hz].
        learning_hz: frame rate [Hz].
    """

    frames: int
    frame_robot_ms: float
    frame_wall_ms: float
    frame_wall_p90_ms: float
    physics_wall_ms: float
    real_time_factor: float
    control_hz: float
    learning_hz: float


def benchmark(
    frames: int = 200,
    timestep: float = 0.002,
    frame_ticks: int = 10,
    progress: Callable[[int], None] | None = None,
) -> BenchResult:
    """Time the frame simulator on the workbench scene (stand plan, press 8 N per hand).

    Args:
        frames: frames to time (after 5 warm-up frames).
        timestep: physics/controller tick [s].
        frame_ticks: ticks per frame.
        progress: called with each timed frame's index.

    Returns:
        The timings.
    """
    config = replace(SimConfig(), timestep=timestep, frame_ticks=frame_ticks)
    sim = ToolSim(config)
    sim.reset(seed=0)
    sim.set_target_forces(np.array([[0.0, 8.0], [0.0, 8.0]]))
    for _ in range(5):
        sim.step_frame()
    walls = []
    for k in range(frames):
        t0 = time.perf_counter()
        sim.step_frame()
        walls.append(time.perf_counter() - t0)
        if progress is not None:
            progress(k)
    data = mujoco.MjData(sim.model)
    data.qpos[:] = sim.data.qpos
    data.ctrl[:] = sim.data.ctrl
    n = min(frames, 100) * frame_ticks
    t0 = time.perf_counter()
    for _ in range(n):
        mujoco.mj_step(sim.model, data)
    physics = (time.perf_counter() - t0) / n * frame_ticks
    wall = float(np.median(walls))
    robot_ms = 1000.0 * timestep * frame_ticks
    return BenchResult(
        frames=frames,
        frame_robot_ms=robot_ms,
        frame_wall_ms=1000.0 * wall,
        frame_wall_p90_ms=1000.0 * float(np.percentile(walls, 90)),
        physics_wall_ms=1000.0 * physics,
        real_time_factor=robot_ms / (1000.0 * wall),
        control_hz=1.0 / timestep,
        learning_hz=1.0 / (timestep * frame_ticks),
    )
