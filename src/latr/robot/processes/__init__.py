"""Process models of the tools: what the tool does to the work piece and what it feels back.

A process model runs in :meth:`latr.robot.sim.ToolSim.add_tick_callback` (every physics tick,
before ``mj_step``) and writes the process forces on the tool body (``data.xfrc_applied``), so
that the wrist F/T sensors measure them like any contact force.

- :mod:`latr.robot.processes.common`: what the models share (scene look-ups, the work
  piece's contact, the tool's force, :class:`~latr.robot.processes.common.ToolProcess`).
- :mod:`latr.robot.processes.saw`: hacksaw on a softwood bar (chip formation, friction,
  skating, binding, stick-slip, kerf depth), with the per-tick :class:`SawTrace` a sound
  synthesiser needs.
- :mod:`latr.robot.processes.planer`: Japanese planer (kanna) on the edge of a board (sole
  seating on the wood, chip set by the blade's protrusion, skipping, digging in, tear-out
  against the grain, the surface left behind).
"""

from latr.robot.processes.planer import (
    PlanerConfig,
    PlanerError,
    PlanerProcess,
    PlanerRegime,
    PlanerSummary,
    PlanerTrace,
)
from latr.robot.processes.saw import (
    CutForces,
    FrictionState,
    SawConfig,
    SawError,
    SawProcess,
    SawRegime,
    SawStep,
    SawTrace,
    cut_forces,
    friction_coefficient,
    friction_step,
    linear_loads,
    regime_of,
    saw_forces,
    winkler_loads,
)

__all__ = [
    "CutForces",
    "FrictionState",
    "PlanerConfig",
    "PlanerError",
    "PlanerProcess",
    "PlanerRegime",
    "PlanerSummary",
    "PlanerTrace",
    "SawConfig",
    "SawError",
    "SawProcess",
    "SawRegime",
    "SawStep",
    "SawTrace",
    "cut_forces",
    "friction_coefficient",
    "friction_step",
    "linear_loads",
    "regime_of",
    "saw_forces",
    "winkler_loads",
]
