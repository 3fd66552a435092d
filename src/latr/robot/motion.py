"""Offline motion generation (paper II-A): tool pose sequence and F_def to a joint trajectory.

The paper's offline component takes a heuristic sequence of tool poses P_i^tool and of target
contact reaction forces F_i^def and turns them into joint positions theta_i "by using full-body
inverse kinematics and torque distribution optimization [16]", the latter so that "the motor
temperature [does not rise], and makes it possible for the robot to operate continuously".

This module does that on the MuJoCo humanoid (names from :mod:`latr.robot.types`):

1. Heuristic strokes: :func:`sawing_stroke` (hacksaw push/pull along the blade while pressing)
   and :func:`planing_stroke` (Japanese planer, a pressed pull toward the body and a lifted
   return). Each gives ``tool_poses [N, 7]`` and ``f_def [N, 2, 3]``.
2. Full-body IK per sample with mink (:func:`generate_motion`), warm-started from the previous
   sample. Stage 1 (reach): a FrameTask per hand site at ``P_i^tool`` composed with the tool's
   grip site (the hands are welded site-to-site to the tool, so the hand site must coincide with
   the grip site), the sole sites held at their starting poses as equality constraints of the QP
   (feet fixed), a CoM task keeping the robot's centre of mass over the centre of the support
   polygon (x, y), a PostureTask towards the starting posture and one towards the previous
   sample (smoothness), and the joint limits (``ConfigurationLimit``); iterated to convergence.
3. Torque distribution optimisation (stage 2, ``MotionConfig(optimize_torque=True)``): a
   :class:`LoadTask` whose error is the static joint torques scaled by the motor limits,
   ``tau_j / tau_max_j``, so that its least-squares term is the load cost
   ``sum_j (tau_j / tau_max_j)^2`` (:func:`load_cost`). It is minimised (with the posture
   regulariser) by mink QPs that hold the hands, feet and CoM as *equality constraints*: the
   descent stays in the null space of the IK tasks, i.e. among the IK solutions it picks the
   posture whose motors work least. Its Jacobian is by finite differences; steps are halved
   until the objective decreases and the held tasks stay within a tenth of their tolerances.
   ``optimize_torque=False`` gives plain IK (stage 1 only) for comparison.

Static torques (:func:`static_load`) are those of the floating-base robot standing on both
feet: ``S^T tau = g(q) - J_h^T F_h - J_c^T f_c`` with the gravity torques ``g`` (MuJoCo
``mj_rne`` at zero velocity), the hand forces ``F_h`` (``F_def`` plus the tool's weight shared by
the hands) and the two sole wrenches ``f_c``. The double support leaves ``f_c`` undetermined
(6 equations for 12 unknowns); we take the foot wrenches that minimise the same load cost
subject to the base's equilibrium, unilateral contact, centre of pressure inside each sole, a
friction pyramid and a bound on the torsional friction (a 12-variable QP, daqp). This is also a
torque distribution [16]: the optimiser chooses how the weight is shared between the legs.

Balance: the plan keeps the CoM over the support centre, and the real-time controller adds the
feed-forward CoM shift for the force it realises (paper II-C 2)). ``balance_shift=True`` plans
that shift for F_def instead (:func:`balance_shift`), for plans played without that controller.

Sign convention: ``f_def`` is the *reaction* force on each hand (what a wrist force sensor
reads, the force the tool exerts on the hand), world frame [N]. Pressing a saw down on the wood
gives a positive z component; pushing it forward against the cut gives a component opposite to
the push.

Safety (issue 3, item 8): an unreachable tool pose (hand residual above tolerance after
convergence), hand forces that need a joint torque above its motor limit, or hand forces that
the feet cannot balance (no admissible foot wrenches) raise :class:`MotionError` naming the
sample index and the offending quantity.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import NamedTuple

import mink
import mujoco
import numpy as np
import qpsolvers
from mink.tasks import BaseTask

from latr.robot.types import FEET, HANDS, MotionPlan

TOOL_GRIPS = ("tool_grip_r", "tool_grip_l")
"""Sites on the tool where the right and left hand hold it (model name contract)."""

ROOT_JOINT = "root"
"""Free joint of the robot's base body (model name contract)."""


class MotionError(ValueError):
    """A tool motion cannot be generated: unreachable pose, or forces beyond the robot."""


# --------------------------------------------------------------------------------------------
# Heuristic strokes: P_i^tool and F_i^def (paper II-A, "determined heuristically").
# --------------------------------------------------------------------------------------------


def _unit(v: np.ndarray, name: str) -> np.ndarray:
    v = np.asarray(v, dtype=float)
    n = float(np.linalg.norm(v))
    if v.shape != (3,) or n < 1e-9:
        raise ValueError(f"{name} must be a non-zero 3-vector, got {v!r}")
    return v / n


def sawing_stroke(
    start_pose: np.ndarray,
    n_samples: int = 40,
    stroke_length: float = 0.20,
    press_force: float = 20.0,
    drive_force: float = 15.0,
    direction: np.ndarray | None = None,
    hand_share: tuple[float, float] = (0.5, 0.5),
) -> tuple[np.ndarray, np.ndarray]:
    """One hacksaw reciprocation: push along the blade and pull back while pressing down.

    The paper's episode is "a movement in which the hacksaw was reciprocated once" (IV-B). The
    tool keeps its orientation; its position moves by ``d(s) = L/2 (1 - cos 2 pi s)`` along
    ``direction`` for the phase ``s = i / N`` (push for ``s < 1/2``, pull after). The heuristic
    target reaction force on the hands is the press reaction (up) plus the cutting resistance
    against the motion, ``-drive_force sin(2 pi s) direction``, shared between the hands.

    Args:
        start_pose: tool pose at the start of the stroke, position and quaternion (w, x, y, z),
            ``[7]`` [m].
        n_samples: number of samples N of the stroke.
        stroke_length: L, amplitude of the push [m].
        press_force: total downward press on the wood, seen as an upward reaction [N].
        drive_force: peak total cutting resistance along the blade [N].
        direction: push direction in the world frame ``[3]``; default the tool's x axis
            projected on the horizontal plane.
        hand_share: fraction of the force taken by the (right, left) hand; sums to 1.

    Returns:
        ``(tool_poses [N, 7], f_def [N, 2, 3])``: poses [m] and reaction forces per hand
        (right, left) in the world frame [N].
    """
    s = np.arange(n_samples) / n_samples
    d = 0.5 * stroke_length * (1.0 - np.cos(2.0 * np.pi * s))
    drive = -drive_force * np.sin(2.0 * np.pi * s)
    return _stroke(
        start_pose, d, np.zeros_like(s), press_force * np.ones_like(s), drive, direction, hand_share
    )


def planing_stroke(
    start_pose: np.ndarray,
    n_samples: int = 40,
    stroke_length: float = 0.12,
    press_force: float = 30.0,
    drive_force: float = 20.0,
    lift: float = 0.03,
    pull_fraction: float = 0.6,
    direction: np.ndarray | None = None,
    hand_share: tuple[float, float] = (0.5, 0.5),
) -> tuple[np.ndarray, np.ndarray]:
    """One Japanese planer (kanna) stroke: a pressed pull toward the body and a lifted return.

    A kanna cuts on the pull. During the first ``pull_fraction`` of the stroke the tool moves
    by ``-L`` along ``direction`` (cosine ease) while pressed down; the wood's resistance acts
    on the hands along ``+direction``. Then it is lifted by ``lift`` (half sine) and brought back
    with no contact force.

    Args:
        start_pose: tool pose at the start, ``[7]`` (position [m], quaternion w, x, y, z).
        n_samples: number of samples N.
        stroke_length: L, length of the pull [m].
        press_force: total downward press during the pull (upward reaction) [N].
        drive_force: total cutting resistance during the pull [N].
        lift: height of the return above the wood [m].
        pull_fraction: part of the stroke spent cutting, in (0, 1).
        direction: the *push* direction (away from the body) in the world frame ``[3]``;
            default the tool's x axis projected on the horizontal plane.
        hand_share: fraction of the force taken by the (right, left) hand; sums to 1.

    Returns:
        ``(tool_poses [N, 7], f_def [N, 2, 3])`` as in :func:`sawing_stroke`.
    """
    if not 0.0 < pull_fraction < 1.0:
        raise ValueError(f"pull_fraction must be in (0, 1), got {pull_fraction}")
    s = np.arange(n_samples) / n_samples
    pull = s < pull_fraction
    u = np.where(pull, s / pull_fraction, (s - pull_fraction) / (1.0 - pull_fraction))
    ease = 0.5 * (1.0 - np.cos(np.pi * u))
    d = np.where(pull, -stroke_length * ease, -stroke_length * (1.0 - ease))
    z = np.where(pull, 0.0, lift * np.sin(np.pi * u))
    press = np.where(pull, press_force, 0.0)
    drive = np.where(pull, drive_force * np.sin(np.pi * u), 0.0)
    return _stroke(start_pose, d, z, press, drive, direction, hand_share)


def _stroke(
    start_pose: np.ndarray,
    d: np.ndarray,
    z: np.ndarray,
    press: np.ndarray,
    drive: np.ndarray,
    direction: np.ndarray | None,
    hand_share: tuple[float, float],
) -> tuple[np.ndarray, np.ndarray]:
    start_pose = np.asarray(start_pose, dtype=float)
    if start_pose.shape != (7,):
        raise ValueError(
            f"start_pose must be [7] (x, y, z, qw, qx, qy, qz), got {start_pose.shape}"
        )
    share = np.asarray(hand_share, dtype=float)
    if share.shape != (2,) or np.any(share < 0) or abs(share.sum() - 1.0) > 1e-9:
        raise ValueError(
            f"hand_share must be two non-negative numbers summing to 1, got {hand_share}"
        )
    if direction is None:
        rot = np.empty(9)
        mujoco.mju_quat2Mat(rot, start_pose[3:] / np.linalg.norm(start_pose[3:]))
        axis = rot.reshape(3, 3)[:, 0].copy()
        axis[2] = 0.0
        direction = axis
    u = _unit(np.asarray(direction, dtype=float), "direction")
    n = d.shape[0]
    poses = np.tile(start_pose, (n, 1))
    poses[:, :3] += d[:, None] * u[None, :]
    poses[:, 2] += z
    total = press[:, None] * np.array([0.0, 0.0, 1.0]) + drive[:, None] * u[None, :]
    f_def = share[None, :, None] * total[:, None, :]
    return poses, f_def


# --------------------------------------------------------------------------------------------
# Configuration and model bookkeeping.
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class MotionConfig:
    """Settings of :func:`generate_motion` (tasks, weights, tolerances, contact model)."""

    optimize_torque: bool = True
    """Add the torque distribution optimisation (paper II-A, [16]); False gives plain IK."""
    hand_cost: float = 100.0
    """mink FrameTask cost of each hand site (position [1/m] and orientation [1/rad])."""
    foot_cost: float = 300.0
    """mink FrameTask cost of each sole site; the feet stay where they start."""
    com_cost: float = 30.0
    """Cost of the CoM task (x, y only) [1/m]."""
    balance_shift: bool = False
    """Shift the CoM target by the static balance shift of F_def (:func:`balance_shift`), so
    that the plan alone keeps the centre of pressure at the support centre. Off by default:
    the real-time controller's feed-forward balance (paper II-C 2)) adds that shift at run time
    for the force it is asked to realise, and a plan that already contains it would get it
    twice."""
    posture_cost: float = 3e-2
    """Cost of the PostureTask regulariser towards the starting posture [1/rad]."""
    smooth_cost: float = 0.1
    """Cost of a PostureTask towards the previous sample's solution [1/rad] (smooth plans; in
    the reach stage only, so that it does not hold the torque optimisation back)."""
    load_cost_weight: float = 0.3
    """Cost of the LoadTask (error ``tau / tau_max``, unitless) against the posture regulariser
    in the torque distribution stage (which holds the hand, foot and CoM tasks exactly)."""
    joint_weights: tuple[float, ...] | None = None
    """Relative weight ``w_j`` of each actuated joint (model order) in the optimised objective
    ``sum_j (w_j tau_j / tau_max_j)^2``; None: all 1, the load cost itself. E.g.
    :func:`latr.robot.thermal.heat_weights` weighs joints by their motors' heating."""
    load_gain: float = 1.0
    """Gain of the LoadTask: full Gauss-Newton steps, made safe by the step halving of stage 2."""
    damping: float = 1e-4
    """Levenberg-Marquardt damping of the IK QP."""
    ik_dt: float = 1.0
    """Integration step of the differential IK [s] (only scales the QP's velocity)."""
    max_iters_first: int = 150
    """IK iterations for the first sample (starting from the initial posture)."""
    max_iters: int = 40
    """IK iterations for each later sample (warm-started from the previous one)."""
    max_load_iters_first: int = 100
    """Iterations of the torque distribution stage for the first sample (null-space steps):
    enough to converge there, so that later samples only track the optimum."""
    max_load_iters: int = 15
    """Iterations of the torque distribution stage for each later sample."""
    step_tol: float = 1e-5
    """Stop iterating when the IK step is below this norm [rad or m]."""
    position_tol: float = 3e-3
    """Largest hand position residual accepted [m]; above it the pose is unreachable."""
    orientation_tol: float = 0.03
    """Largest hand orientation residual accepted [rad]."""
    foot_tol: float = 1e-3
    """Largest sole position residual accepted [m]."""
    com_tol: float = 5e-3
    """Largest horizontal CoM residual accepted [m]."""
    torque_margin: float = 1.0
    """A static torque above ``torque_margin * tau_max`` is an error (1.0: the motor limit)."""
    include_tool_weight: bool = True
    """Add the tool's weight, shared equally by the hands, to the hand forces."""
    friction: float = 0.6
    """Friction coefficient of the soles on the floor (friction pyramid)."""
    foot_half_size: tuple[float, float] | None = None
    """Half length and half width of a sole [m] for the centre of pressure constraint; None
    takes the box geom of the sole's body in the model, else (0.10, 0.06)."""
    min_normal_force: float = 1.0
    """Smallest normal force per foot in the contact model [N] (both feet stay loaded)."""
    fd_eps: float = 1e-5
    """Step of the finite-difference Jacobian of the LoadTask [rad or m]."""
    solver: str = "daqp"
    """qpsolvers backend for the IK and contact QPs."""

    def __post_init__(self) -> None:
        """Validate the solver name against the installed qpsolvers backends."""
        if self.solver not in qpsolvers.available_solvers:
            raise ValueError(
                f"unknown QP solver {self.solver!r}; available: {qpsolvers.available_solvers}"
            )


class _Layout:
    """Index bookkeeping of a humanoid model for motion generation (built once per model)."""

    def __init__(self, model: mujoco.MjModel, config: MotionConfig) -> None:
        def need(kind: mujoco.mjtObj, name: str) -> int:
            idx = mujoco.mj_name2id(model, kind, name)
            if idx < 0:
                raise MotionError(f"the model has no {kind.name[6:].lower()} named {name!r}")
            return idx

        self.root_jnt = need(mujoco.mjtObj.mjOBJ_JOINT, ROOT_JOINT)
        if model.jnt_type[self.root_jnt] != mujoco.mjtJoint.mjJNT_FREE:
            raise MotionError(f"joint {ROOT_JOINT!r} must be a free joint")
        self.root_body = int(model.jnt_bodyid[self.root_jnt])
        self.hand_sites = [need(mujoco.mjtObj.mjOBJ_SITE, n) for n in HANDS]
        self.foot_sites = [need(mujoco.mjtObj.mjOBJ_SITE, n) for n in FEET]
        self.grip_sites = [need(mujoco.mjtObj.mjOBJ_SITE, n) for n in TOOL_GRIPS]
        self.tool_body = int(model.site_bodyid[self.grip_sites[0]])
        if int(model.site_bodyid[self.grip_sites[1]]) != self.tool_body:
            raise MotionError(f"sites {TOOL_GRIPS} must be on the same tool body")

        # Bodies of the robot: the subtree of the root body.
        in_robot = np.zeros(model.nbody, dtype=bool)
        for b in range(model.nbody):
            a = b
            while a > 0 and a != self.root_body:
                a = int(model.body_parentid[a])
            in_robot[b] = a == self.root_body
        self.in_robot = in_robot
        self.robot_dofs = np.flatnonzero(in_robot[model.dof_bodyid])
        root_dof = int(model.jnt_dofadr[self.root_jnt])
        self.base_dofs = np.arange(root_dof, root_dof + 6)
        # A free tool body (its own free joint) gets its qpos set to P_i^tool directly.
        self.tool_qpos: int | None = None
        if not in_robot[self.tool_body] and model.body_jntnum[self.tool_body] > 0:
            j = int(model.body_jntadr[self.tool_body])
            if model.jnt_type[j] == mujoco.mjtJoint.mjJNT_FREE:
                self.tool_qpos = int(model.jnt_qposadr[j])
        self.tool_mass = float(model.body_subtreemass[self.tool_body])

        # Actuated joints (position actuators named like their joints, forcerange = limit).
        act_dofs, names, limits = [], [], []
        for a in range(model.nu):
            if model.actuator_trntype[a] != mujoco.mjtTrn.mjTRN_JOINT:
                continue
            j = int(model.actuator_trnid[a, 0])
            act_dofs.append(int(model.jnt_dofadr[j]))
            names.append(model.actuator(a).name)
            lim = float(
                max(abs(model.actuator_forcerange[a, 0]), abs(model.actuator_forcerange[a, 1]))
            )
            if not model.actuator_forcelimited[a] or lim <= 0:
                raise MotionError(f"actuator {names[-1]!r} has no forcerange (motor torque limit)")
            limits.append(lim)
        if not act_dofs:
            raise MotionError("the model has no joint actuators")
        self.act_dofs = np.asarray(act_dofs)
        self.joint_names = tuple(names)
        self.tau_max = np.asarray(limits)
        if config.joint_weights is None:
            self.joint_weights = np.ones(len(names))
        else:
            self.joint_weights = np.asarray(config.joint_weights, dtype=float)
            if self.joint_weights.shape != (len(names),) or np.any(self.joint_weights < 0):
                raise MotionError(
                    f"joint_weights must be {len(names)} non-negative numbers (one per actuated "
                    f"joint, in the order {self.joint_names}), got {config.joint_weights}"
                )

        if config.foot_half_size is not None:
            self.foot_half = np.asarray(config.foot_half_size, dtype=float)
        else:
            # The box geom of the sole's body nearest to the sole site is the sole.
            self.foot_half = np.array([0.10, 0.06])
            site = self.foot_sites[0]
            body = int(model.site_bodyid[site])
            best = np.inf
            for g in range(model.ngeom):
                if model.geom_bodyid[g] != body or model.geom_type[g] != mujoco.mjtGeom.mjGEOM_BOX:
                    continue
                dist = float(np.linalg.norm(model.geom_pos[g] - model.site_pos[site]))
                if dist < best:
                    best = dist
                    self.foot_half = model.geom_size[g, :2].copy()


def tool_pose(model: mujoco.MjModel, data: mujoco.MjData) -> np.ndarray:
    """Pose of the tool body (the body carrying the grip sites) after forward kinematics.

    Args:
        model: humanoid model with the workbench scene.
        data: its data, kinematics computed.

    Returns:
        Position and quaternion (w, x, y, z) in the world frame, ``[7]`` [m].
    """
    body = int(model.site_bodyid[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, TOOL_GRIPS[0])])
    return np.concatenate([data.xpos[body], data.xquat[body]])


def initial_qpos(model: mujoco.MjModel, keyframe: str = "stand") -> np.ndarray:
    """The robot's starting configuration: keyframe ``keyframe`` if the model has it, else qpos0.

    Args:
        model: humanoid model.
        keyframe: keyframe name.

    Returns:
        ``qpos [nq]``.
    """
    key = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_KEY, keyframe)
    return model.key_qpos[key].copy() if key >= 0 else model.qpos0.copy()


def _grip_targets(model: mujoco.MjModel, layout: _Layout, pose: np.ndarray) -> list[mink.SE3]:
    """Hand site targets: tool pose composed with each grip site's pose in the tool frame."""
    t_tool = mink.SE3(wxyz_xyz=np.concatenate([pose[3:] / np.linalg.norm(pose[3:]), pose[:3]]))
    out = []
    for s in layout.grip_sites:
        t_grip = mink.SE3(
            wxyz_xyz=np.concatenate([model.site_quat[s], model.site_pos[s]]),
        )
        out.append(t_tool @ t_grip)
    return out


# --------------------------------------------------------------------------------------------
# Static load: joint torques of a posture under gravity and hand forces.
# --------------------------------------------------------------------------------------------


class StaticLoad(NamedTuple):
    """Static joint torques of a posture (see :func:`static_load`).

    Attributes:
        tau: torque of each actuated joint, ``[nu]`` [N m].
        foot_wrench: wrench of the floor on each sole (right, left), force and moment in the
            world frame at the sole site, ``[2, 6]`` [N, N m].
        feasible: whether the foot wrenches satisfy the contact constraints (unilateral,
            centre of pressure in the sole, friction); False means the feet cannot balance.
        active: mask of the contact inequality rows that are active at the solution ``[22]``.
    """

    tau: np.ndarray
    foot_wrench: np.ndarray
    feasible: bool
    active: np.ndarray


def load_cost(tau: np.ndarray, tau_max: np.ndarray) -> np.ndarray:
    """Motor load cost ``sum_j (tau_j / tau_max_j)^2`` (the quantity the optimisation lowers).

    Args:
        tau: joint torques ``[..., nu]`` [N m].
        tau_max: motor torque limits ``[nu]`` [N m].

    Returns:
        Cost ``[...]`` (unitless).
    """
    return np.sum((np.asarray(tau) / tau_max) ** 2, axis=-1)


class _StaticSolver:
    """Static torques of the floating-base robot on two feet (a small QP over foot wrenches)."""

    def __init__(self, model: mujoco.MjModel, layout: _Layout, config: MotionConfig) -> None:
        self.model = model
        self.layout = layout
        self.config = config
        self.data = mujoco.MjData(model)
        nv = model.nv
        self._jp = np.zeros((3, nv))
        self._jr = np.zeros((3, nv))
        self._bias = np.zeros(nv)
        self._g_hands = np.zeros((2, 3))
        if config.include_tool_weight:
            self._g_hands[:] = 0.5 * layout.tool_mass * model.opt.gravity
        self.tool_weight_share = self._g_hands.copy()
        """Tool weight carried by each hand ``[2, 3]`` [N] (zero without include_tool_weight)."""
        self.weights = layout.joint_weights
        """Relative weight of each joint's scaled torque in the load objective ``[nu]``."""
        w = self.weights / layout.tau_max
        self._w2 = w**2
        self._build_selectors()

    def __call__(
        self, qpos: np.ndarray, f_hands: np.ndarray, active: np.ndarray | None = None
    ) -> StaticLoad:
        """Static torques at ``qpos [nq]`` with reaction forces ``f_hands [2, 3]`` [N].

        With ``active`` (a boolean mask of the contact inequality rows), the QP is replaced by
        its KKT system with those rows as equalities: the exact local solution for a fixed
        active set, smooth in ``qpos``, which the finite differences of :class:`LoadTask` use.
        """
        m, d, lay, cfg = self.model, self.data, self.layout, self.config
        d.qpos[:] = qpos
        d.qvel[:] = 0.0
        mujoco.mj_kinematics(m, d)
        mujoco.mj_comPos(m, d)
        # Gravity torques of the robot's bodies (zero velocity, zero acceleration).
        mujoco.mj_rne(m, d, 0, self._bias)
        gen = self._bias.copy()
        forces = np.asarray(f_hands, dtype=float) + self._g_hands
        for s, f in zip(lay.hand_sites, forces, strict=True):
            mujoco.mj_jacSite(m, d, self._jp, None, s)
            gen -= self._jp.T @ f
        jc = np.zeros((m.nv, 12))
        rots = []
        for k, s in enumerate(lay.foot_sites):
            mujoco.mj_jacSite(m, d, self._jp, self._jr, s)
            jc[:, 6 * k : 6 * k + 3] = self._jp.T
            jc[:, 6 * k + 3 : 6 * k + 6] = self._jr.T
            # The floor is flat: sole axes = the sole's heading only (a tilt of the sole frame
            # would mix the large free yaw moment into the CoP rows).
            yaw = np.arctan2(d.site_xmat[s, 3], d.site_xmat[s, 0])
            c_, s_ = np.cos(yaw), np.sin(yaw)
            rots.append(np.array([[c_, -s_, 0.0], [s_, c_, 0.0], [0.0, 0.0, 1.0]]))
        # Base rows: equilibrium of the floating base; joint rows: the motor torques.
        a_eq = jc[lay.base_dofs]
        b_eq = gen[lay.base_dofs]
        bj = jc[lay.act_dofs]
        aj = gen[lay.act_dofs]
        h = 2.0 * (bj.T @ (self._w2[:, None] * bj)) + 1e-9 * np.eye(12)
        c = -2.0 * bj.T @ (self._w2 * aj)
        g_in, h_in = self._contact_constraints(rots)
        if active is None:
            f = qpsolvers.solve_qp(h, c, g_in, h_in, a_eq, b_eq, solver=cfg.solver)
            feasible = f is not None
            if f is None:
                # No admissible wrench: least-squares balance without contact constraints.
                f = self._kkt(h, c, a_eq, b_eq)
                active = np.zeros(g_in.shape[0], dtype=bool)
            else:
                active = g_in @ f - h_in > -1e-6 * (1.0 + np.abs(h_in))
        else:
            feasible = True
            f = self._kkt(
                h, c, np.vstack([a_eq, g_in[active]]), np.concatenate([b_eq, h_in[active]])
            )
        tau = aj - bj @ f
        return StaticLoad(tau=tau, foot_wrench=f.reshape(2, 6), feasible=feasible, active=active)

    @staticmethod
    def _kkt(h: np.ndarray, c: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """Minimiser of ``f^T h f / 2 + c^T f`` subject to ``a f = b`` (KKT system)."""
        n, k = h.shape[0], a.shape[0]
        kkt = np.zeros((n + k, n + k))
        kkt[:n, :n] = h
        kkt[:n, n:] = a.T
        kkt[n:, :n] = a
        rhs = np.concatenate([-c, b])
        try:
            return np.linalg.solve(kkt, rhs)[:n]
        except np.linalg.LinAlgError:  # dependent active rows
            return np.linalg.lstsq(kkt, rhs, rcond=None)[0][:n]

    def _contact_constraints(self, rots: list[np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
        """Rows ``G f <= h``: unilateral, CoP inside the sole, friction pyramid, per foot.

        On the sole-frame wrench ``(fx, fy, fz, mx, my, mz) = R^T (world force, world moment)``
        (``R``: the sole's heading on the flat floor): ``fz >= f_min``, ``|mx| <= hy fz``,
        ``|my| <= hx fz`` (centre of pressure inside the sole), ``|fx|, |fy| <= mu / sqrt(2)
        fz`` (friction pyramid) and ``|mz| <= mu min(hx, hy) fz`` (a conservative bound on the
        torsional friction).
        """
        g = np.zeros((2 * self._sel.shape[0], 12))
        for k, rot in enumerate(rots):
            rt = np.zeros((6, 6))
            rt[:3, :3] = rot.T
            rt[3:, 3:] = rot.T
            g[k * self._sel.shape[0] : (k + 1) * self._sel.shape[0], 6 * k : 6 * k + 6] = (
                self._sel @ rt
            )
        return g, self._rhs

    def _build_selectors(self) -> None:
        """Constant rows of :meth:`_contact_constraints` on one foot's local wrench."""
        hx, hy = self.layout.foot_half
        mu = self.config.friction / np.sqrt(2.0)
        e = np.eye(6)
        fx, fy, fz, mx, my, mz = e
        mu_z = self.config.friction * min(hx, hy)
        rows = [-fz, mx - hy * fz, -mx - hy * fz, my - hx * fz, -my - hx * fz]
        rows += [fx - mu * fz, -fx - mu * fz, fy - mu * fz, -fy - mu * fz]
        rows += [mz - mu_z * fz, -mz - mu_z * fz]
        self._sel = np.vstack(rows)
        rhs = np.zeros(len(rows))
        rhs[0] = -self.config.min_normal_force
        self._rhs = np.concatenate([rhs, rhs])


def static_load(
    model: mujoco.MjModel,
    qpos: np.ndarray,
    f_hands: np.ndarray,
    config: MotionConfig | None = None,
) -> StaticLoad:
    """Static joint torques of a standing posture holding the tool with hand forces.

    ``S^T tau = g(q) - J_h^T F_h - J_c^T f_c``: gravity torques ``g`` of the robot's bodies,
    hand forces ``F_h = f_hands + m_tool g / 2`` at the hand sites, and the floor's wrenches
    ``f_c`` on both soles, chosen to minimise :func:`load_cost` subject to the base's
    equilibrium and the contact constraints (module docstring).

    Args:
        model: humanoid model (workbench scene).
        qpos: configuration ``[nq]``.
        f_hands: reaction force on each hand (right, left), world frame, ``[2, 3]`` [N].
        config: contact model settings; default :class:`MotionConfig`.

    Returns:
        :class:`StaticLoad` with ``tau [nu]`` [N m].
    """
    config = config or MotionConfig()
    return _StaticSolver(model, _Layout(model, config), config)(qpos, f_hands)


# --------------------------------------------------------------------------------------------
# mink tasks: robot CoM (xy) and the load (torque distribution) task.
# --------------------------------------------------------------------------------------------


class RobotComTask(mink.Task):
    """CoM of the robot's subtree (not of body 1, which may be scenery), x and y only."""

    k: int = 2

    def __init__(self, root_body: int, cost: float) -> None:
        """Regulate the robot's CoM ``(x, y)`` [m].

        Args:
            root_body: id of the robot's base body.
            cost: cost of the task [1/m].
        """
        super().__init__(cost=np.full(2, cost), gain=1.0)
        self.root_body = root_body
        self.target = np.zeros(2)

    def compute_error(self, configuration: mink.Configuration) -> np.ndarray:
        """CoM ``(x, y)`` minus target, ``[2]`` [m]."""
        return configuration.data.subtree_com[self.root_body, :2] - self.target

    def compute_jacobian(self, configuration: mink.Configuration) -> np.ndarray:
        """Jacobian of the CoM ``(x, y)``, ``[2, nv]``."""
        jac = np.empty((3, configuration.nv))
        mujoco.mj_jacSubtreeCom(configuration.model, configuration.data, jac, self.root_body)
        return jac[:2]


class LoadTask(mink.Task):
    """Torque distribution task: error ``w tau(q) / tau_max`` so the QP lowers the load cost.

    The static torques come from :class:`_StaticSolver` with the current hand forces; ``w`` are
    ``MotionConfig.joint_weights`` (default 1). The Jacobian ``d(w tau / tau_max) / dq`` is by
    forward finite differences on the robot's degrees of freedom (the tool's are left at zero).
    """

    def __init__(self, solver: _StaticSolver, cost: float, gain: float, eps: float) -> None:
        """Build the task.

        Args:
            solver: static torque solver of the model.
            cost: task cost (unitless error).
            gain: task gain in [0, 1].
            eps: finite-difference step [rad or m].
        """
        super().__init__(cost=np.full(solver.layout.tau_max.shape[0], cost), gain=gain)
        self.solver = solver
        self.eps = eps
        self.f_hands = np.zeros((2, 3))

    def scaled_torque(self, qpos: np.ndarray, active: np.ndarray | None = None) -> np.ndarray:
        """``w tau / tau_max`` at ``qpos [nq]``, ``[nu]`` (``active``: as in ``_StaticSolver``)."""
        tau = self.solver(qpos, self.f_hands, active).tau
        return self.solver.weights * tau / self.solver.layout.tau_max

    def compute_error(self, configuration: mink.Configuration) -> np.ndarray:
        """Scaled static torques ``[nu]``."""
        return self.scaled_torque(configuration.q)

    def compute_jacobian(self, configuration: mink.Configuration) -> np.ndarray:
        """Finite-difference Jacobian ``[nu, nv]``."""
        model = configuration.model
        q0 = configuration.q.copy()
        # Differentiate with the contact QP's active set frozen: a smooth local model (a
        # change of active set inside the step would make the difference quotient jump).
        active = self.solver(q0, self.f_hands).active
        e0 = self.scaled_torque(q0, active)
        jac = np.zeros((e0.shape[0], model.nv))
        dq = np.zeros(model.nv)
        q = np.empty_like(q0)
        for i in self.solver.layout.robot_dofs:
            dq[:] = 0.0
            dq[i] = self.eps
            q[:] = q0
            mujoco.mj_integratePos(model, q, dq, 1.0)
            jac[:, i] = (self.scaled_torque(q, active) - e0) / self.eps
        return jac


# --------------------------------------------------------------------------------------------
# Motion generation.
# --------------------------------------------------------------------------------------------


class MotionLoad(NamedTuple):
    """Static load along a plan (see :func:`plan_load`).

    Attributes:
        joint_names: actuated joint names ``[nu]``.
        tau_max: motor torque limits ``[nu]`` [N m].
        tau: static joint torques per sample ``[N, nu]`` [N m].
        cost: load cost per sample ``[N]`` (unitless).
    """

    joint_names: tuple[str, ...]
    tau_max: np.ndarray
    tau: np.ndarray
    cost: np.ndarray


def generate_motion(
    model: mujoco.MjModel,
    tool_poses: np.ndarray,
    f_def: np.ndarray,
    dt: float,
    config: MotionConfig | None = None,
    qpos_init: np.ndarray | None = None,
    progress: Callable[[int], None] | None = None,
) -> MotionPlan:
    """Joint trajectory theta_i for a tool pose sequence by full-body IK (paper II-A).

    Per sample: set the hand targets from ``P_i^tool``, keep the soles at their starting poses
    and the robot's CoM (x, y) over the middle of the two soles, regularise towards the
    starting posture, and (with ``config.optimize_torque``) lower the motors' static load
    (:class:`LoadTask`); iterate mink's differential IK from the previous sample's solution
    until the step is below ``config.step_tol``. Then check the residuals and the torques.

    Args:
        model: humanoid model with the workbench scene (names of :mod:`latr.robot.types`).
        tool_poses: P_i^tool, pose of the tool body per sample, position and quaternion
            (w, x, y, z), ``[N, 7]`` [m].
        f_def: F_i^def, reaction force per hand (right, left), world frame, ``[N, 2, 3]`` [N].
        dt: time between samples [s].
        config: settings; default :class:`MotionConfig` (with the torque optimisation).
        qpos_init: starting configuration ``[nq]``; default keyframe ``stand``.
        progress: called with the index of each finished sample (for progress bars).

    Returns:
        :class:`~latr.robot.types.MotionPlan` with ``qpos [N, nq]``.

    Raises:
        MotionError: a tool pose is unreachable (hand, foot residual above tolerance), a hand
            force needs a joint torque beyond its limit, or the feet cannot balance it.
    """
    config = config or MotionConfig()
    tool_poses = np.array(tool_poses, dtype=float)
    f_def = np.asarray(f_def, dtype=float)
    n = tool_poses.shape[0]
    if tool_poses.ndim != 2 or tool_poses.shape[1] != 7 or n == 0:
        raise ValueError(f"tool_poses must be [N, 7] with N > 0, got {tool_poses.shape}")
    if f_def.shape != (n, 2, 3):
        raise ValueError(f"f_def must be [N, 2, 3] = [{n}, 2, 3], got {f_def.shape}")
    if dt <= 0:
        raise ValueError(f"dt must be positive, got {dt}")
    norms = np.linalg.norm(tool_poses[:, 3:], axis=1)
    if np.any(norms < 1e-9):
        raise ValueError("tool_poses have a zero quaternion")
    tool_poses[:, 3:] /= norms[:, None]

    layout = _Layout(model, config)
    statics = _StaticSolver(model, layout, config)
    q = initial_qpos(model) if qpos_init is None else np.asarray(qpos_init, dtype=float).copy()
    if layout.tool_qpos is not None:
        q[layout.tool_qpos : layout.tool_qpos + 7] = tool_poses[0]
    cfg = mink.Configuration(model, q)

    hand_tasks = [
        mink.FrameTask(
            name,
            "site",
            position_cost=config.hand_cost,
            orientation_cost=config.hand_cost,
            lm_damping=1.0,
        )
        for name in HANDS
    ]
    foot_tasks = [
        mink.FrameTask(
            name, "site", position_cost=config.foot_cost, orientation_cost=config.foot_cost
        )
        for name in FEET
    ]
    for task in foot_tasks:
        task.set_target_from_configuration(cfg)
    com_task = RobotComTask(layout.root_body, config.com_cost)
    sole_xy = np.array([cfg.data.site_xpos[s, :2] for s in layout.foot_sites])
    support_centre = sole_xy.mean(axis=0)
    floor_z = float(np.mean([cfg.data.site_xpos[s, 2] for s in layout.foot_sites]))
    robot_weight = float(model.body_subtreemass[layout.root_body]) * float(
        np.linalg.norm(model.opt.gravity)
    )
    com_task.target = support_centre.copy()
    posture = mink.PostureTask(model, cost=config.posture_cost)
    posture.set_target(q)
    # Smoothness: a posture task towards the previous sample's solution.
    previous = mink.PostureTask(model, cost=config.smooth_cost)
    previous.set_target(q)
    load_task = LoadTask(statics, config.load_cost_weight, config.load_gain, config.fd_eps)
    # Stage 1 keeps the soles exactly in place (equality constraints; the floating base makes
    # them always satisfiable away from the leg joints' limits) and weighs the rest.
    reach_tasks: list[BaseTask] = [*hand_tasks, com_task, posture, previous]
    fixed_feet: list[mink.Task] = list(foot_tasks)
    # Stage 2 holds the hands, feet and CoM as equality constraints of the QP, so the load and
    # posture terms act exactly in their null space (to first order, re-linearised each step).
    hold: list[mink.Task] = [*hand_tasks, *foot_tasks, com_task]
    load_tasks: list[BaseTask] = [load_task, posture]
    limits = [mink.ConfigurationLimit(model)]

    qpos = np.zeros((n, model.nq))
    hand_pos = np.zeros((n, 2, 3))
    for i in range(n):
        if layout.tool_qpos is not None:
            q = cfg.q.copy()
            q[layout.tool_qpos : layout.tool_qpos + 7] = tool_poses[i]
            cfg.update(q)
        targets = _grip_targets(model, layout, tool_poses[i])
        for task, target in zip(hand_tasks, targets, strict=True):
            task.set_target(target)
        if config.balance_shift:
            points = np.array([t.translation() for t in targets])
            points[:, 2] -= floor_z
            forces = f_def[i] + statics.tool_weight_share
            com_task.target = support_centre + balance_shift(
                points, forces, support_centre, robot_weight
            )
        load_task.f_hands = f_def[i]
        previous.set_target(cfg.q)
        # Stage 1, reach: weighted IK of all tasks from the previous sample's solution.
        iters = config.max_iters_first if i == 0 else config.max_iters
        for _ in range(iters):
            try:
                vel = mink.solve_ik(
                    cfg,
                    reach_tasks,
                    config.ik_dt,
                    config.solver,
                    damping=config.damping,
                    limits=limits,
                    constraints=fixed_feet,
                )
            except mink.NoSolutionFound as err:
                raise MotionError(
                    f"tool pose {i} is unreachable: no IK step keeps the feet fixed within the "
                    f"joint limits ({err})"
                ) from err
            cfg.integrate_inplace(vel, config.ik_dt)
            if np.linalg.norm(vel) * config.ik_dt < config.step_tol:
                break
        # Stage 2, torque distribution optimisation [16] among the IK solutions.
        if config.optimize_torque:
            n_load = config.max_load_iters_first if i == 0 else config.max_load_iters
            _optimize_load(cfg, load_tasks, hold, limits, config, n_load)
        _check_sample(i, cfg, hand_tasks, foot_tasks, com_task, config)
        load = statics(cfg.q, f_def[i])
        _check_load(i, load, layout, config)
        qpos[i] = cfg.q
        hand_pos[i] = [cfg.data.site_xpos[s] for s in layout.hand_sites]
        if progress is not None:
            progress(i)
    return MotionPlan(
        dt=float(dt), qpos=qpos, tool_pose=tool_poses.copy(), hand_pos=hand_pos, f_def=f_def.copy()
    )


def _stage_objective(cfg: mink.Configuration, tasks: list[BaseTask]) -> float:
    """Weighted sum of squared task errors (the QP's objective at zero step)."""
    total = 0.0
    for task in tasks:
        assert isinstance(task, mink.Task)
        total += float(np.sum((task.cost * task.compute_error(cfg)) ** 2))
    return total


def _hold_residual(cfg: mink.Configuration, hold: list[mink.Task]) -> float:
    """Largest error of the held tasks (hands, feet, CoM) [m or rad]."""
    return max(float(np.max(np.abs(task.compute_error(cfg)))) for task in hold)


def _optimize_load(
    cfg: mink.Configuration,
    load_tasks: list[BaseTask],
    hold: list[mink.Task],
    limits: Sequence[mink.Limit],
    config: MotionConfig,
    max_iters: int,
) -> None:
    """Null-space descent of the load (and posture) objective with the hold tasks as equalities.

    Each step solves mink's QP with ``hold`` as equality constraints, then re-projects on the
    constraint manifold (two minimum-norm corrections). A step is kept only if it lowers the
    objective and keeps the held tasks within a tenth of the tolerances; otherwise it is halved
    (three times at most) and the stage stops.
    """
    tol = 0.1 * min(config.position_tol, config.orientation_tol, config.foot_tol)
    best = _stage_objective(cfg, load_tasks)
    for _ in range(max_iters):
        q0 = cfg.q.copy()
        try:
            vel = mink.solve_ik(
                cfg,
                load_tasks,
                config.ik_dt,
                config.solver,
                damping=config.damping,
                limits=limits,
                constraints=hold,
            )
        except mink.NoSolutionFound:
            return
        accepted = False
        for alpha in (1.0, 0.5, 0.25, 0.125):
            cfg.update(q0)
            cfg.integrate_inplace(vel, alpha * config.ik_dt)
            try:
                for _ in range(2):
                    corr = mink.solve_ik(
                        cfg,
                        [],
                        config.ik_dt,
                        config.solver,
                        damping=config.damping,
                        limits=limits,
                        constraints=hold,
                    )
                    cfg.integrate_inplace(corr, config.ik_dt)
            except mink.NoSolutionFound:
                continue
            value = _stage_objective(cfg, load_tasks)
            if value < best and _hold_residual(cfg, hold) < tol:
                accepted = True
                break
        if not accepted:
            cfg.update(q0)
            return
        step = float(np.linalg.norm(cfg.q - q0))
        best = value
        if step < config.step_tol:
            return


def _check_sample(
    i: int,
    cfg: mink.Configuration,
    hand_tasks: list[mink.FrameTask],
    foot_tasks: list[mink.FrameTask],
    com_task: RobotComTask,
    config: MotionConfig,
) -> None:
    """Raise :class:`MotionError` listing every residual above its tolerance at sample ``i``."""
    problems = []
    for name, task in zip(HANDS, hand_tasks, strict=True):
        err = task.compute_error(cfg)
        pos, rot = float(np.linalg.norm(err[:3])), float(np.linalg.norm(err[3:]))
        if pos > config.position_tol or rot > config.orientation_tol:
            problems.append(f"{name} residual {pos * 1e3:.1f} mm, {np.degrees(rot):.1f} deg")
    for name, task in zip(FEET, foot_tasks, strict=True):
        pos = float(np.linalg.norm(task.compute_error(cfg)[:3]))
        if pos > config.foot_tol:
            problems.append(f"{name} moved {pos * 1e3:.1f} mm with the feet fixed")
    com = float(np.linalg.norm(com_task.compute_error(cfg)))
    if com > config.com_tol:
        problems.append(f"centre of mass {com * 1e3:.1f} mm off the support centre")
    if problems:
        raise MotionError(
            f"tool pose {i} is unreachable: {'; '.join(problems)} (tolerances: hands "
            f"{config.position_tol * 1e3:.1f} mm, {np.degrees(config.orientation_tol):.1f} deg; "
            f"feet {config.foot_tol * 1e3:.1f} mm; CoM {config.com_tol * 1e3:.1f} mm)"
        )


def balance_shift(
    points: np.ndarray, forces: np.ndarray, ref: np.ndarray, weight: float
) -> np.ndarray:
    """Horizontal CoM offset that keeps the centre of pressure at ``ref`` under hand forces.

    Static moment balance about the ground point ``ref``: the floor reaction has no horizontal
    moment about its centre of pressure, so ``W (c - ref) = sum_h [(p_h - ref) F_hz - p_hz F_h,xy]``
    (the same balance as the real-time controller's feed-forward term, paper II-C 2)).

    Args:
        points: where the forces act ``[2, 3]`` [m], z measured from the floor.
        forces: external forces on the robot at those points ``[2, 3]`` [N].
        ref: desired centre of pressure ``[2]`` [m].
        weight: weight carried by the feet besides those forces [N].

    Returns:
        ``[2]`` CoM offset from ``ref`` [m].
    """
    moment = np.zeros(2)
    for p, f in zip(np.asarray(points), np.asarray(forces), strict=True):
        moment += (p[:2] - ref) * f[2] - p[2] * f[:2]
    return moment / weight


def _check_load(i: int, load: StaticLoad, layout: _Layout, config: MotionConfig) -> None:
    if not load.feasible:
        raise MotionError(
            f"sample {i}: the feet cannot balance the hand forces (no floor wrench with both "
            "soles loaded, centre of pressure inside the soles and within friction); lower F_def "
            "or plan the balancing CoM shift (MotionConfig(balance_shift=True))"
        )
    ratio = np.abs(load.tau) / layout.tau_max
    j = int(np.argmax(ratio))
    if ratio[j] > config.torque_margin:
        raise MotionError(
            f"sample {i}: F_def needs {abs(load.tau[j]):.1f} N m at joint "
            f"{layout.joint_names[j]!r}, beyond its motor limit {layout.tau_max[j]:.1f} N m "
            f"({ratio[j]:.2f} x); lower F_def"
        )


def plan_load(
    model: mujoco.MjModel, plan: MotionPlan, config: MotionConfig | None = None
) -> MotionLoad:
    """Static joint torques and load cost along a plan (with its F_def).

    Args:
        model: the model the plan was generated for.
        plan: a motion plan.
        config: contact model settings; default :class:`MotionConfig`.

    Returns:
        :class:`MotionLoad` with ``tau [N, nu]`` [N m] and ``cost [N]``.
    """
    config = config or MotionConfig()
    layout = _Layout(model, config)
    statics = _StaticSolver(model, layout, config)
    tau = np.array([statics(q, f).tau for q, f in zip(plan.qpos, plan.f_def, strict=True)])
    return MotionLoad(
        joint_names=layout.joint_names,
        tau_max=layout.tau_max.copy(),
        tau=tau,
        cost=load_cost(tau, layout.tau_max),
    )


def hand_residuals(model: mujoco.MjModel, plan: MotionPlan) -> np.ndarray:
    """Distance of each hand site from its grip target along a plan.

    Args:
        model: the model the plan was generated for.
        plan: a motion plan.

    Returns:
        ``[N, 2]`` (right, left) position errors [m].
    """
    layout = _Layout(model, MotionConfig())
    data = mujoco.MjData(model)
    out = np.zeros((plan.qpos.shape[0], 2))
    for i, (q, pose) in enumerate(zip(plan.qpos, plan.tool_pose, strict=True)):
        data.qpos[:] = q
        mujoco.mj_kinematics(model, data)
        for k, (site, target) in enumerate(
            zip(layout.hand_sites, _grip_targets(model, layout, pose), strict=True)
        ):
            out[i, k] = float(np.linalg.norm(data.site_xpos[site] - target.translation()))
    return out
