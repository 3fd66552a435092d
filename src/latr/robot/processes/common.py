"""What the process models share: MuJoCo look-ups, the work piece's contact, the tool's force.

A process model (:mod:`latr.robot.processes.saw`, :mod:`latr.robot.processes.planer`) binds to a
scene (:func:`lookup` of its bodies, sites, geoms and sensors, :func:`check_box` of the work
piece, :func:`own_contact`), runs as a :class:`~latr.robot.sim.ToolSim` tick callback
(:meth:`ToolProcess.attach`) and writes its force on the tool body every tick
(:meth:`ToolProcess._apply`), keeping what it applied so that a change replaces it (the
simulator's other ``xfrc_applied`` users, a teacher's push, stay untouched).
"""

from __future__ import annotations

import math
from typing import ClassVar

import mujoco
import numpy as np

_COUNTS = {
    mujoco.mjtObj.mjOBJ_BODY: ("body", "nbody"),
    mujoco.mjtObj.mjOBJ_SITE: ("site", "nsite"),
    mujoco.mjtObj.mjOBJ_GEOM: ("geom", "ngeom"),
    mujoco.mjtObj.mjOBJ_SENSOR: ("sensor", "nsensor"),
}
"""What :func:`lookup` calls an object kind and the model's count of them."""


def lookup(model: mujoco.MjModel, kind: mujoco.mjtObj, name: str, error: type[ValueError]) -> int:
    """The id of the ``kind`` named ``name`` in ``model``.

    Raises:
        error: no such name (the message lists the valid ones).
    """
    i = mujoco.mj_name2id(model, kind, name)
    if i < 0:
        what, count = _COUNTS[kind]
        names = [mujoco.mj_id2name(model, kind, j) for j in range(getattr(model, count))]
        valid = sorted(n for n in names if n)
        raise error(f"no {what} {name!r} in the model; valid {what}s: {valid}")
    return int(i)


def check_box(
    model: mujoco.MjModel,
    geom: int,
    center: tuple[float, float, float],
    half_size: tuple[float, float, float],
    error: type[ValueError],
    fields: tuple[str, str, str],
) -> None:
    """Check that the work piece's geom is the axis-aligned box the process model assumes.

    Args:
        model: the scene.
        geom: the work piece's geom id.
        center: the config's centre of the box, world [m].
        half_size: its half sizes [m].
        error: raised on a mismatch.
        fields: (config class, centre field, half size field) for the message.
    """
    scratch = mujoco.MjData(model)
    mujoco.mj_kinematics(model, scratch)
    pos, size = scratch.geom_xpos[geom], model.geom_size[geom]
    if model.geom_type[geom] != mujoco.mjtGeom.mjGEOM_BOX or not (
        np.allclose(pos, center, atol=1e-3) and np.allclose(size, half_size, atol=1e-3)
    ):
        config, center_field, size_field = fields
        name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_GEOM, geom)
        raise error(
            f"the scene's {name!r} geom (centre {np.round(pos, 4).tolist()}, half "
            f"size {np.round(size, 4).tolist()}) does not match {config}({center_field}="
            f"{center}, {size_field}={half_size}); set them alike"
        )


def fit_box(
    model: mujoco.MjModel,
    geom: int,
    center: tuple[float, float, float],
    half_size: tuple[float, float, float],
) -> None:
    """Move and resize the work piece's box geom in place to ``center`` / ``half_size`` [m].

    For a work piece presented differently from the scene's (e.g. a bar turned on the bench so
    that the cut runs across it at an angle, or placed elsewhere); the collision bounds follow.
    The geom's body must be axis-aligned (the scenes' work pieces are).
    """
    size = np.asarray(half_size, dtype=float)
    scratch = mujoco.MjData(model)
    mujoco.mj_kinematics(model, scratch)
    body = int(model.geom_bodyid[geom])
    model.geom_sameframe[geom] = 0  # else MuJoCo places the geom at its body, not geom_pos
    model.geom_pos[geom] = np.asarray(center, dtype=float) - scratch.xpos[body]
    model.geom_size[geom] = size
    model.geom_rbound[geom] = float(np.linalg.norm(size))
    if hasattr(model, "geom_aabb"):  # MuJoCo >= 3.1: local bounding box (centre, half sizes)
        model.geom_aabb[geom, :3] = 0.0
        model.geom_aabb[geom, 3:] = size


def own_contact(model: mujoco.MjModel, work: int, tool: int) -> None:
    """Make the work piece's contact with the tool frictionless: friction is the process's.

    The work geom gets priority over the tool's and ``condim`` 1 (normal force only).
    """
    model.geom_priority[work] = max(int(model.geom_priority[tool]) + 1, 1)
    model.geom_condim[work] = 1


def contact_pairs(data: mujoco.MjData, a: int, b: int) -> np.ndarray:
    """Which of the current contacts are between geoms ``a`` and ``b``, ``bool [ncon]``."""
    g = data.contact.geom[: data.ncon]
    return ((g[:, 0] == a) & (g[:, 1] == b)) | ((g[:, 0] == b) & (g[:, 1] == a))


def site_motion(
    model: mujoco.MjModel, data: mujoco.MjData, site: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A site's frame ``[3, 3]`` (a view), position ``[3]`` and linear velocity ``[3]``, world."""
    rot = data.site_xmat[site].reshape(3, 3)
    origin = data.site_xpos[site].copy()
    v6 = np.zeros(6)
    mujoco.mj_objectVelocity(model, data, mujoco.mjtObj.mjOBJ_SITE, site, v6, 0)
    return rot, origin, v6[3:]


class ToolProcess:
    """Base of a process model that runs as a tick callback and pushes on the tool body.

    A subclass sets :attr:`error`, implements :meth:`bind` and :meth:`tick`, calls
    :meth:`_rewound` at the start of a tick and :meth:`_apply` with the tick's force.
    """

    error: ClassVar[type[ValueError]] = ValueError
    """The process model's own error class (a bad config or scene)."""

    def __init__(self, start: float, length: float, bins: int) -> None:
        """The work piece's profile: ``bins`` bins along world x from ``start`` over ``length``."""
        self.bin_width = length / bins
        """Length of a profile bin along the stroke [m]."""
        self.bin_x = start + (np.arange(bins) + 0.5) * self.bin_width
        """World x of the bin centres ``[K]`` [m]."""
        self.profile = np.zeros(bins)
        """Depth removed below the work piece's top in each bin ``[K]`` [m] (the saw's kerf, the
        planer's shaving)."""
        self._model: mujoco.MjModel | None = None
        self._applied = np.zeros(6)
        self._last_time = -math.inf
        self._dt = 0.002

    def bind(self, model: mujoco.MjModel) -> None:
        """Look up what the process needs in ``model`` and set its contact up."""
        raise NotImplementedError

    def tick(self, model: mujoco.MjModel, data: mujoco.MjData) -> None:
        """Tick callback: read the tool, step the process, write ``xfrc_applied`` on the tool."""
        raise NotImplementedError

    def attach(self, sim: object) -> None:
        """Bind to ``sim.model`` and register :meth:`tick` with ``sim.add_tick_callback``.

        Args:
            sim: a :class:`latr.robot.sim.ToolSim` (anything with ``model`` and
                ``add_tick_callback``) of a scene with the process's tool.
        """
        model = getattr(sim, "model", None)
        add = getattr(sim, "add_tick_callback", None)
        if not isinstance(model, mujoco.MjModel) or add is None:
            raise self.error("attach() needs a ToolSim (with .model and .add_tick_callback)")
        self.bind(model)
        add(self.tick)

    def _rewound(self, data: mujoco.MjData) -> bool:
        """Whether the simulator was reset (its time went back) since the last tick.

        ``mj_resetData`` cleared ``xfrc_applied``: nothing is applied any more.
        """
        t = float(data.time)
        rewound = t < self._last_time
        if rewound:
            self._applied[:] = 0.0
        self._last_time = t
        return rewound

    def _apply(self, data: mujoco.MjData, body: int, wrench: np.ndarray) -> None:
        """Apply ``wrench`` (force, torque at the centre of mass ``[6]``) on ``body`` this tick."""
        data.xfrc_applied[body] += wrench - self._applied
        self._applied = wrench
