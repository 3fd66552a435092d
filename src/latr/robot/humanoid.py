"""The HRP-2-like humanoid: model loading, name lists, limits, wrist F/T and balance quantities.

The model files live in ``latr/robot/model/`` (``hrp2_like.xml`` is the robot, the ``scene_*.xml``
files include it); their dimensions and sources are documented in ``docs/robot.md``. The names
that the rest of the project relies on are listed in :mod:`latr.robot.types`.

All functions take a ``mujoco.MjModel`` and, where state is needed, an ``mujoco.MjData`` on which
at least ``mj_forward`` (or ``mj_step``) has run. Nothing here writes into ``data``.
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path

import mujoco
import numpy as np

from latr.robot.types import FEET, HANDS

MODEL_DIR = Path(str(resources.files("latr.robot") / "model"))
"""Folder of the MuJoCo model files."""

SCENES: dict[str, str] = {
    "workbench": "scene_workbench.xml",
    "humanoid": "scene_humanoid.xml",
    "planer": "scene_planer.xml",
}
"""Scene name -> model file: ``workbench`` = robot + bench + wooden bar + hacksaw held by welds,
``humanoid`` = the robot alone on a floor, ``planer`` = robot + bench + board on its edge +
Japanese planer (kanna) held by welds (same robot posture and grips as ``workbench``)."""

RLEG_JOINTS = (
    "r_hip_yaw",
    "r_hip_roll",
    "r_hip_pitch",
    "r_knee",
    "r_ankle_pitch",
    "r_ankle_roll",
)
LLEG_JOINTS = tuple("l" + name[1:] for name in RLEG_JOINTS)
LEG_JOINTS = RLEG_JOINTS + LLEG_JOINTS
CHEST_JOINTS = ("chest_yaw", "chest_pitch")
HEAD_JOINTS = ("head_yaw", "head_pitch")
RARM_JOINTS = (
    "r_shoulder_pitch",
    "r_shoulder_roll",
    "r_shoulder_yaw",
    "r_elbow",
    "r_wrist_yaw",
    "r_wrist_pitch",
)
LARM_JOINTS = tuple("l" + name[1:] for name in RARM_JOINTS)
ARM_JOINTS = RARM_JOINTS + LARM_JOINTS
GRIPPER_JOINTS = ("r_gripper", "l_gripper")
JOINT_NAMES = LEG_JOINTS + CHEST_JOINTS + HEAD_JOINTS + RARM_JOINTS + ("r_gripper",) + LARM_JOINTS
JOINT_NAMES += ("l_gripper",)
"""The 30 actuated joints in model order (HRP-2: 6 per leg, 2 chest, 2 head, 6+1 per arm)."""

IK_JOINTS = LEG_JOINTS + CHEST_JOINTS + ARM_JOINTS
"""Joints the real-time controller moves (head and grippers are held at their plan values)."""

WRIST_SENSORS = {
    "rhand_tool": ("rwrist_force", "rwrist_torque"),
    "lhand_tool": ("lwrist_force", "lwrist_torque"),
}
ANKLE_SENSORS = {
    "rfoot_sole": ("rankle_force", "rankle_torque"),
    "lfoot_sole": ("lankle_force", "lankle_torque"),
}
HAND_BODIES = {"rhand_tool": "rhand", "lhand_tool": "lhand"}
SOLE_GEOMS = {"rfoot_sole": "rsole", "lfoot_sole": "lsole"}
TOOL_BODY = "tool"
TOOL_GRIPS = {"rhand_tool": "tool_grip_r", "lhand_tool": "tool_grip_l"}
"""Hand site -> site on the tool where that hand holds it (model name contract)."""
GRIP_WELDS = ("grip_r", "grip_l")
ROBOT_ROOT_BODY = "waist"
ROOT_JOINT = "root"
"""Free joint of the robot's base body :data:`ROBOT_ROOT_BODY` (model name contract)."""
GRAVITY = 9.81
"""Magnitude of gravity used by the scenes [m/s^2]."""


def scene_path(scene: str = "workbench") -> Path:
    """Path of a scene's model file.

    Args:
        scene: one of :data:`SCENES`.

    Raises:
        ValueError: unknown scene (the message lists the valid names).
    """
    if scene not in SCENES:
        raise ValueError(f"unknown scene {scene!r}; valid scenes: {sorted(SCENES)}")
    return MODEL_DIR / SCENES[scene]


def load_model(scene: str = "workbench") -> mujoco.MjModel:
    """Load a scene of the HRP-2-like humanoid.

    Args:
        scene: ``"workbench"`` (robot holding the hacksaw over the wooden bar, keyframe ``stand``),
            ``"planer"`` (robot holding a kanna on the edge of a board, keyframe ``stand``) or
            ``"humanoid"`` (robot alone on the floor, keyframe ``stand``).

    Returns:
        The compiled model.
    """
    return mujoco.MjModel.from_xml_path(str(scene_path(scene)))


def joint_ids(model: mujoco.MjModel, names: tuple[str, ...] = JOINT_NAMES) -> np.ndarray:
    """Joint ids of ``names`` ``[n]``."""
    return np.array([model.joint(n).id for n in names], dtype=int)


def qpos_indices(model: mujoco.MjModel, names: tuple[str, ...] = JOINT_NAMES) -> np.ndarray:
    """Addresses of the hinge joints ``names`` in ``qpos`` ``[n]``."""
    return model.jnt_qposadr[joint_ids(model, names)].copy()


def dof_indices(model: mujoco.MjModel, names: tuple[str, ...] = JOINT_NAMES) -> np.ndarray:
    """Addresses of the hinge joints ``names`` in ``qvel`` ``[n]``."""
    return model.jnt_dofadr[joint_ids(model, names)].copy()


def actuator_ids(model: mujoco.MjModel, names: tuple[str, ...] = JOINT_NAMES) -> np.ndarray:
    """Ids of the position actuators of joints ``names`` (actuators are named like joints)."""
    return np.array([model.actuator(n).id for n in names], dtype=int)


def torque_limits(model: mujoco.MjModel, names: tuple[str, ...] = JOINT_NAMES) -> np.ndarray:
    """Motor torque limits of joints ``names`` ``[n]`` [N m] (the actuators' ``forcerange``)."""
    ids = actuator_ids(model, names)
    return np.abs(model.actuator_forcerange[ids]).max(axis=1).copy()


def joint_limits(
    model: mujoco.MjModel, names: tuple[str, ...] = JOINT_NAMES
) -> tuple[np.ndarray, np.ndarray]:
    """Lower and upper position limits of joints ``names``, each ``[n]`` [rad]."""
    rng = model.jnt_range[joint_ids(model, names)]
    return rng[:, 0].copy(), rng[:, 1].copy()


def robot_mass(model: mujoco.MjModel) -> float:
    """Total mass of the humanoid (without the tool) [kg]."""
    return float(model.body_subtreemass[model.body(ROBOT_ROOT_BODY).id])


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Cross product of two 3-vectors (faster than ``np.cross`` for single vectors)."""
    return np.array(
        [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
    )


def has_body(model: mujoco.MjModel, name: str) -> bool:
    """Whether the model has a body called ``name``."""
    return mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, name) >= 0


def raw_wrist_wrench(model: mujoco.MjModel, data: mujoco.MjData, hand: str) -> np.ndarray:
    """Uncompensated 6-axis F/T reading of a wrist, rotated to the world frame.

    MuJoCo's force/torque sensors give the wrench that the forearm exerts on the hand subtree,
    about the sensor site, in the site frame; this returns it in world axes.

    Args:
        model: the scene.
        data: state after ``mj_forward``/``mj_step`` (sensors computed).
        hand: ``"rhand_tool"`` or ``"lhand_tool"``.

    Returns:
        ``[6]``: force [N] then torque about the sensor site [N m], world axes.
    """
    if hand not in WRIST_SENSORS:
        raise ValueError(f"unknown hand {hand!r}; valid hands: {list(HANDS)}")
    f_name, t_name = WRIST_SENSORS[hand]
    rot = data.site_xmat[int(model.sensor(f_name).objid[0])].reshape(3, 3)
    return np.concatenate([rot @ data.sensor(f_name).data, rot @ data.sensor(t_name).data])


def compensated_wrist_wrench(
    model: mujoco.MjModel,
    data: mujoco.MjData,
    hand: str,
    tool_share: float = 0.5,
) -> np.ndarray:
    """Wrist F/T reading with the hand and tool load removed: the contact reaction at that hand.

    Static load compensation as on a real robot: the known weight of the hand (the sensor's child
    subtree) and a share of the tool's weight, acting at their centres of mass, are removed from
    the reading. The result is the reaction wrench of the environment (the wood) transmitted to
    the robot through that hand; the two hands' results sum to the contact wrench on the tool,
    and both are ~0 while the tool is held in free air.

    Sign: the force that the tool exerts on the hand, minus the tool load share; pressing the
    tool down on the wood gives a positive z component (the wood pushes back up).

    Args:
        model: the scene.
        data: state after ``mj_forward``/``mj_step`` (sensors computed).
        hand: ``"rhand_tool"`` or ``"lhand_tool"``.
        tool_share: fraction of the tool's weight carried by this hand (0 in the ``humanoid``
            scene, where there is no tool).

    Returns:
        ``[6]``: reaction force [N] and torque about the wrist sensor site [N m], world axes.
    """
    if hand not in WRIST_SENSORS:
        raise ValueError(f"unknown hand {hand!r}; valid hands: {list(HANDS)}")
    f_name = WRIST_SENSORS[hand][0]
    site_id = int(model.sensor(f_name).objid[0])
    p = data.site_xpos[site_id].copy()
    raw = raw_wrist_wrench(model, data, hand)
    g = np.array([0.0, 0.0, -GRAVITY])
    body = model.body(HAND_BODIES[hand]).id
    m_h = float(model.body_subtreemass[body])
    c_h = data.subtree_com[body].copy()
    # Newton-Euler of the hand subtree at rest: F_sensor + F_tool->hand + m_h g = 0.
    force = -raw[:3] - m_h * g
    torque = -raw[3:] - _cross(c_h - p, m_h * g)
    if tool_share > 0.0 and has_body(model, TOOL_BODY):
        tool = model.body(TOOL_BODY).id
        m_t = float(model.body_subtreemass[tool])
        c_t = data.subtree_com[tool].copy()
        force -= tool_share * m_t * g
        torque -= _cross(c_t - p, tool_share * m_t * g)
    return np.concatenate([force, torque])


def sole_contact_forces(
    model: mujoco.MjModel, data: mujoco.MjData
) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """Contact points and normal forces between each sole and the floor.

    Returns:
        For each foot site name in :data:`latr.robot.types.FEET`: ``(points [k, 3] [m],
        normal forces [k] [N])``; ``k`` may be 0.
    """
    geom_to_foot = {model.geom(g).id: foot for foot, g in SOLE_GEOMS.items()}
    out: dict[str, tuple[list[np.ndarray], list[float]]] = {f: ([], []) for f in FEET}
    f6 = np.zeros(6)
    for i in range(data.ncon):
        con = data.contact[i]
        foot = geom_to_foot.get(int(con.geom1), geom_to_foot.get(int(con.geom2)))
        if foot is None:
            continue
        mujoco.mj_contactForce(model, data, i, f6)
        normal = con.frame[:3]
        # Force on the sole, world z component of the normal force.
        fn = abs(float(f6[0] * normal[2]))
        out[foot][0].append(con.pos.copy())
        out[foot][1].append(fn)
    return {
        f: (np.array(pts).reshape(-1, 3), np.array(fns, dtype=float))
        for f, (pts, fns) in out.items()
    }


def center_of_pressure(model: mujoco.MjModel, data: mujoco.MjData) -> np.ndarray:
    """Centre of pressure of the floor reaction under both feet.

    Returns:
        ``[2]`` world ``(x, y)`` [m]; NaN when no sole touches the floor (the robot is airborne
        or has fallen: callers treat this as a fall).
    """
    pts, fns = [], []
    for p, fn in sole_contact_forces(model, data).values():
        pts.append(p)
        fns.append(fn)
    p_all = np.concatenate(pts)
    f_all = np.concatenate(fns)
    total = float(f_all.sum())
    if total <= 1e-6:
        return np.full(2, np.nan)
    return (f_all[:, None] * p_all[:, :2]).sum(axis=0) / total


def sole_corners(model: mujoco.MjModel, data: mujoco.MjData, foot: str) -> np.ndarray:
    """The four bottom corners of a sole box in the world ``[4, 3]`` [m]."""
    geom = model.geom(SOLE_GEOMS[foot]).id
    half = model.geom_size[geom]
    rot = data.geom_xmat[geom].reshape(3, 3)
    pos = data.geom_xpos[geom]
    local = np.array(
        [[sx * half[0], sy * half[1], -half[2]] for sx, sy in ((1, 1), (-1, 1), (-1, -1), (1, -1))]
    )
    return pos + local @ rot.T


def convex_hull_2d(points: np.ndarray) -> np.ndarray:
    """Convex hull of 2-D points (Andrew's monotone chain), counter-clockwise ``[k, 2]``."""
    pts = sorted({(float(x), float(y)) for x, y in np.asarray(points)[:, :2]})
    if len(pts) <= 2:
        return np.array(pts).reshape(-1, 2)

    def cross(o: tuple[float, float], a: tuple[float, float], b: tuple[float, float]) -> float:
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])

    lower: list[tuple[float, float]] = []
    for p in pts:
        while len(lower) >= 2 and cross(lower[-2], lower[-1], p) <= 0:
            lower.pop()
        lower.append(p)
    upper: list[tuple[float, float]] = []
    for p in reversed(pts):
        while len(upper) >= 2 and cross(upper[-2], upper[-1], p) <= 0:
            upper.pop()
        upper.append(p)
    return np.array(lower[:-1] + upper[:-1])


def support_polygon(
    model: mujoco.MjModel, data: mujoco.MjData, min_force: float = 5.0
) -> np.ndarray:
    """Support polygon: convex hull of the soles that carry load.

    Args:
        model: the scene.
        data: state after ``mj_forward``/``mj_step``.
        min_force: a foot counts as in contact when its floor normal force exceeds this [N].

    Returns:
        Vertices ``[k, 2]`` world ``(x, y)`` [m], counter-clockwise; ``k = 0`` when no foot is in
        contact.
    """
    forces = sole_contact_forces(model, data)
    corners = [
        sole_corners(model, data, foot)[:, :2]
        for foot in FEET
        if float(forces[foot][1].sum()) > min_force
    ]
    if not corners:
        return np.zeros((0, 2))
    return convex_hull_2d(np.concatenate(corners))


def polygon_margin(point: np.ndarray, polygon: np.ndarray) -> float:
    """Signed distance from a point to the boundary of a convex polygon [m].

    Args:
        point: ``[2]``.
        polygon: counter-clockwise vertices ``[k, 2]`` (``k >= 3``).

    Returns:
        Positive inside (distance to the nearest edge), negative outside; ``-inf`` for a
        degenerate polygon or a non-finite point.
    """
    if len(polygon) < 3 or not np.all(np.isfinite(point)):
        return -np.inf
    edge = np.roll(polygon, -1, axis=0) - polygon
    normal = np.stack([-edge[:, 1], edge[:, 0]], axis=1)  # inward for counter-clockwise
    normal /= np.linalg.norm(normal, axis=1, keepdims=True)
    return float(np.min(np.sum(normal * (point - polygon), axis=1)))


def balance_state(
    model: mujoco.MjModel, data: mujoco.MjData, min_force: float = 5.0
) -> tuple[np.ndarray, np.ndarray, float]:
    """Centre of pressure, support polygon and the CoP's margin, from one pass over contacts.

    Returns:
        ``(cop [2] (NaN if airborne), polygon [k, 2], margin [m])`` as
        :func:`center_of_pressure`, :func:`support_polygon` and :func:`polygon_margin`.
    """
    forces = sole_contact_forces(model, data)
    p_all = np.concatenate([forces[f][0] for f in FEET])
    f_all = np.concatenate([forces[f][1] for f in FEET])
    total = float(f_all.sum())
    cop = (f_all @ p_all[:, :2]) / total if total > 1e-6 else np.full(2, np.nan)
    corners = [
        sole_corners(model, data, foot)[:, :2]
        for foot in FEET
        if float(forces[foot][1].sum()) > min_force
    ]
    polygon = convex_hull_2d(np.concatenate(corners)) if corners else np.zeros((0, 2))
    return cop, polygon, polygon_margin(cop, polygon)


class BalanceMonitor:
    """Fast centre of pressure / support polygon / margin for one model (ids cached).

    Meant to run every controller tick. With ``source="contacts"`` it equals
    :func:`balance_state` (floor contact forces); with ``source="ankle_ft"`` the CoP is computed
    from the two ankle 6-axis F/T sensors as on the real robot: the ground wrench of each foot is
    the sensor wrench minus the foot's weight (static foot), and its CoP the point of the sole
    plane where that wrench has no horizontal moment.

    Args:
        model: the scene.
        min_force: a foot counts as in contact above this normal force [N].
        source: ``"ankle_ft"`` or ``"contacts"``.
    """

    def __init__(
        self, model: mujoco.MjModel, min_force: float = 5.0, source: str = "ankle_ft"
    ) -> None:
        if source not in ("ankle_ft", "contacts"):
            raise ValueError(f"unknown CoP source {source!r}; valid: ['ankle_ft', 'contacts']")
        self.model = model
        self.min_force = min_force
        self.source = source
        self._ft = []
        for foot in FEET:
            f_name, t_name = ANKLE_SENSORS[foot]
            sf, st = model.sensor(f_name).id, model.sensor(t_name).id
            site = int(model.sensor_objid[sf])
            body = int(model.site_bodyid[site])
            self._ft.append(
                (
                    int(model.sensor_adr[sf]),
                    int(model.sensor_adr[st]),
                    site,
                    body,
                    float(model.body_subtreemass[body]),
                    model.site(foot).id,
                )
            )
        self._ft_f = np.array([[a + k for k in range(3)] for a, *_ in self._ft])
        self._ft_t = np.array([[ft[1] + k for k in range(3)] for ft in self._ft])
        self._ft_site = np.array([ft[2] for ft in self._ft])
        self._ft_body = np.array([ft[3] for ft in self._ft])
        self._ft_weight = np.array([[0.0, 0.0, -GRAVITY * ft[4]] for ft in self._ft])
        self._ft_sole = np.array([ft[5] for ft in self._ft])
        self.sole_geoms = np.array([model.geom(SOLE_GEOMS[f]).id for f in FEET])
        self.half = model.geom_size[self.sole_geoms].copy()  # [2, 3]
        signs = np.array([[1, 1], [-1, 1], [-1, -1], [1, -1]], dtype=float)
        self.local = np.stack(
            [np.column_stack([signs * h[:2], np.full(4, -h[2])]) for h in self.half]
        )  # [2, 4, 3]
        self.pyramidal = model.opt.cone == mujoco.mjtCone.mjCONE_PYRAMIDAL
        self.cache_tol = 2e-4
        """The polygon is recomputed when a sole's centre moves more than this [m]."""
        self._cache: tuple | None = None

    def foot_forces(self, data: mujoco.MjData) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Sole contacts: ``(points [k, 3], normal forces [k], foot index [k])``."""
        n = data.ncon
        if n == 0:
            return np.zeros((0, 3)), np.zeros(0), np.zeros(0, dtype=int)
        geom = data.contact.geom[:n]
        is_r = (geom == self.sole_geoms[0]).any(axis=1)
        is_l = (geom == self.sole_geoms[1]).any(axis=1)
        sel = np.flatnonzero(is_r | is_l)
        if len(sel) == 0:
            return np.zeros((0, 3)), np.zeros(0), np.zeros(0, dtype=int)
        pos = data.contact.pos[sel].copy()
        dim = data.contact.dim[sel]
        adr = data.contact.efc_address[sel]
        if self.pyramidal and np.all(dim == 3) and np.all(adr >= 0):
            # Pyramidal cone, condim 3: the normal force is the sum of the 4 edge forces.
            fn = data.efc_force[adr[:, None] + np.arange(4)].sum(axis=1)
        else:
            f6 = np.zeros(6)
            fn = np.empty(len(sel))
            for k, i in enumerate(sel):
                mujoco.mj_contactForce(self.model, data, int(i), f6)
                fn[k] = f6[0]
        fn = np.abs(fn * data.contact.frame[sel, 2])
        foot = np.where(is_r[sel], 0, 1)
        return pos, fn, foot

    def ankle_cops(self, data: mujoco.MjData) -> tuple[np.ndarray, np.ndarray]:
        """Per-foot CoP from the ankle F/T sensors: ``(cop [2, 2] [m], normal force [2] [N])``.

        Plain-float arithmetic: this runs every controller tick.
        """
        cops = np.zeros((2, 2))
        fz = np.zeros(2)
        sd = data.sensordata
        for i, (af, at, site, body, mass, sole) in enumerate(self._ft):
            r = data.site_xmat[site].tolist()
            f = sd[af : af + 3].tolist()
            tq = sd[at : at + 3].tolist()
            px, py, pz = data.site_xpos[site].tolist()
            cx, cy, _ = data.subtree_com[body].tolist()
            w = GRAVITY * mass  # foot weight, acting down at its centre of mass
            # ground force on the foot = -(R f_sensor) - m g  (static foot)
            fx = -(r[0] * f[0] + r[1] * f[1] + r[2] * f[2])
            fy = -(r[3] * f[0] + r[4] * f[1] + r[5] * f[2])
            fzi = -(r[6] * f[0] + r[7] * f[1] + r[8] * f[2]) + w
            # ground torque about the sensor = -(R tau_sensor) - (c - p) x (0, 0, -w)
            tx = -(r[0] * tq[0] + r[1] * tq[1] + r[2] * tq[2]) + (cy - py) * w
            ty = -(r[3] * tq[0] + r[4] * tq[1] + r[5] * tq[2]) - (cx - px) * w
            h = pz - float(data.site_xpos[sole][2])
            fz[i] = fzi
            if abs(fzi) > 1e-6:
                cops[i, 0] = px + (-ty - h * fx) / fzi
                cops[i, 1] = py + (tx - h * fy) / fzi
        return cops, fz

    def __call__(self, data: mujoco.MjData) -> tuple[np.ndarray, np.ndarray, float]:
        """``(cop [2] (NaN if airborne), support polygon [k, 2], CoP margin [m])``."""
        if self.source == "ankle_ft":
            cops, fz = self.ankle_cops(data)
            fz = np.maximum(fz, 0.0)
            total = float(fz.sum())
            cop = (fz @ cops) / total if total > 1e-6 else np.full(2, np.nan)
            loaded = tuple(i for i in range(2) if fz[i] > self.min_force)
        else:
            pos, fn, foot = self.foot_forces(data)
            total = float(fn.sum())
            cop = (fn @ pos[:, :2]) / total if total > 1e-6 else np.full(2, np.nan)
            loaded = tuple(i for i in range(2) if float(fn[foot == i].sum()) > self.min_force)
        if not loaded:
            return cop, np.zeros((0, 2)), -np.inf
        key = data.geom_xpos[self.sole_geoms]  # a tilting sole moves its centre too
        if (
            self._cache is None
            or self._cache[0] != loaded
            or np.max(np.abs(self._cache[1] - key)) > self.cache_tol
        ):
            pts = []
            for i in loaded:
                g = self.sole_geoms[i]
                rot = data.geom_xmat[g].reshape(3, 3)
                pts.append(data.geom_xpos[g] + self.local[i] @ rot.T)
            polygon = convex_hull_2d(np.concatenate(pts)[:, :2])
            edge = np.roll(polygon, -1, axis=0) - polygon
            normal = np.stack([-edge[:, 1], edge[:, 0]], axis=1)
            normal /= np.linalg.norm(normal, axis=1, keepdims=True)
            self._cache = (loaded, key, polygon, normal)
        polygon, normal = self._cache[2], self._cache[3]
        if len(polygon) < 3 or not np.all(np.isfinite(cop)):
            return cop, polygon, -np.inf
        margin = float(np.min(np.sum(normal * (cop - polygon), axis=1)))
        return cop, polygon, margin


def base_tilt(model: mujoco.MjModel, data: mujoco.MjData) -> float:
    """Angle between the waist's z axis and the world vertical [rad]."""
    rot = data.body(ROBOT_ROOT_BODY).xmat.reshape(3, 3)
    return float(np.arccos(np.clip(rot[2, 2], -1.0, 1.0)))


def robot_com(model: mujoco.MjModel, data: mujoco.MjData) -> np.ndarray:
    """Centre of mass of the humanoid (without the tool) ``[3]`` [m]."""
    return data.subtree_com[model.body(ROBOT_ROOT_BODY).id].copy()
