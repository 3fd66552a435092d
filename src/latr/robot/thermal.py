"""First-order motor temperature model per joint (paper II-A: why torque distribution matters).

The paper optimises the torque distribution because it "prevents the motor temperature from
rising, and makes it possible for the robot to operate continuously for a long time". This
module estimates that temperature from a joint torque history.

Model (one thermal node per motor, winding and housing lumped):

    C dT/dt = R i^2 - (T - T_amb) / R_th,      i = tau / k_tau

with the copper loss ``R i^2`` of a DC motor whose current is proportional to the joint torque;
``k_tau = k_t G eta`` [N m/A] folds the motor's torque constant, the gear ratio and the gear
efficiency into the joint torque per ampere. With the time constant ``tau_th = R_th C`` the step
response is

    T(t) = T_ss + (T(0) - T_ss) exp(-t / tau_th),   T_ss = T_amb + R_th R (tau / k_tau)^2.

:func:`simulate_temperature` integrates this exactly for torques held constant over each sample
(zero-order hold), so a long session of thousands of strokes costs one vector update per sample.
One node with the motor's (slow) thermal time constant ignores the winding's fast rise of tens
of seconds; over a session of tens of minutes it is the slow node that matters.

Motor classes (estimates). HRP-2's joints use DC motors of about 20-150 W with harmonic drives.
The values below are of the order of the catalogue data of brushed DC motors of those powers
(Maxon RE 40 / RE 35 / RE 25 class: terminal resistance, torque constant, thermal resistance
winding-housing plus housing-ambient, motor thermal time constant) with a harmonic-drive
reduction of 100-200 and ~80 % efficiency. They are estimates for a simulated robot, not HRP-2's
measured values; what the model shows reliably is the *relative* heating of two motions.

==========  =====  ==========  ========  ========  ========================================
class       R Ω    k_tau N m/A R_th K/W  tau_th s  used for (by torque limit tau_max)
==========  =====  ==========  ========  ========  ========================================
``150W``    1.2    9.6         6.6       1100      tau_max >= 150 N m (hip roll/pitch, knee,
                                                   ankle pitch, chest pitch)
``90W``     0.8    5.0         7.8       1000      50 <= tau_max < 150 (hip yaw, ankle roll,
                                                   chest yaw, shoulder, elbow)
``20W``     2.3    1.6         16.0      600       tau_max < 50 (wrist, head, gripper)
==========  =====  ==========  ========  ========  ========================================

E.g. a knee holding 30 N m draws ``30 / 9.6 = 3.1 A``, dissipates ``1.2 * 3.1^2 = 12 W`` and
settles ``6.6 * 12 = 77 K`` above ambient: standing in a bent-knee posture is what heats a
humanoid's legs, which is why the torque distribution of the posture matters over a session.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np


@dataclass(frozen=True)
class MotorClass:
    """Thermal parameters of one class of joint motor (estimates, see the module docstring)."""

    name: str
    """Label of the class (e.g. ``"150W"``)."""
    resistance: float
    """Winding resistance R [Ω]."""
    torque_per_amp: float
    """k_tau = k_t G eta: joint torque per motor current [N m/A] (i = tau / k_tau)."""
    thermal_resistance: float
    """Thermal resistance to ambient R_th (winding-housing plus housing-ambient) [K/W]."""
    time_constant: float
    """Thermal time constant tau_th = R_th C [s]."""
    max_temperature: float = 155.0
    """Largest admissible winding temperature [deg C] (insulation class of such motors)."""

    def __post_init__(self) -> None:
        """Check that every parameter is positive."""
        for key in ("resistance", "torque_per_amp", "thermal_resistance", "time_constant"):
            if getattr(self, key) <= 0:
                raise ValueError(f"MotorClass {self.name!r}: {key} must be positive")

    @property
    def heat_capacity(self) -> float:
        """C = tau_th / R_th [J/K]."""
        return self.time_constant / self.thermal_resistance

    def loss(self, tau: float) -> float:
        """Copper loss ``R (tau / k_tau)^2`` at joint torque ``tau`` [N m], in [W]."""
        return self.resistance * (tau / self.torque_per_amp) ** 2


MOTOR_CLASSES: dict[str, MotorClass] = {
    "150W": MotorClass("150W", 1.2, 9.6, 6.6, 1100.0),
    "90W": MotorClass("90W", 0.8, 5.0, 7.8, 1000.0),
    "20W": MotorClass("20W", 2.3, 1.6, 16.0, 600.0),
}
"""The motor classes of the module docstring's table."""


def motor_class_for(tau_max: float) -> MotorClass:
    """Motor class of a joint from its torque limit (big joints have big motors).

    Args:
        tau_max: the joint's torque limit [N m].

    Returns:
        ``150W`` for ``tau_max >= 150``, ``90W`` for ``50 <= tau_max < 150``, else ``20W``.
    """
    if tau_max >= 150.0:
        return MOTOR_CLASSES["150W"]
    if tau_max >= 50.0:
        return MOTOR_CLASSES["90W"]
    return MOTOR_CLASSES["20W"]


@dataclass(frozen=True)
class ThermalParams:
    """Thermal model of a robot's joints: torque limit and motor class per joint."""

    tau_max: tuple[float, ...]
    """Torque limit of each joint ``[nj]`` [N m]."""
    motors: tuple[MotorClass, ...]
    """Motor class of each joint ``[nj]``."""
    ambient: float = 25.0
    """Ambient (and initial) temperature T_amb [deg C]."""
    joint_names: tuple[str, ...] = field(default=())
    """Optional joint names ``[nj]`` for reports."""

    def __post_init__(self) -> None:
        """Check that the per-joint tuples agree in length."""
        if len(self.tau_max) != len(self.motors):
            raise ValueError(
                f"tau_max has {len(self.tau_max)} joints but motors has {len(self.motors)}"
            )
        if self.joint_names and len(self.joint_names) != len(self.tau_max):
            raise ValueError(f"joint_names must have {len(self.tau_max)} entries")
        if any(t <= 0 for t in self.tau_max):
            raise ValueError("every tau_max must be positive")

    @classmethod
    def from_limits(
        cls,
        tau_max: np.ndarray,
        joint_names: tuple[str, ...] = (),
        ambient: float = 25.0,
    ) -> ThermalParams:
        """Parameters with each joint's motor class chosen by :func:`motor_class_for`.

        Args:
            tau_max: torque limits ``[nj]`` [N m].
            joint_names: optional names ``[nj]``.
            ambient: ambient temperature [deg C].
        """
        limits = tuple(float(t) for t in np.asarray(tau_max, dtype=float))
        return cls(
            tau_max=limits,
            motors=tuple(motor_class_for(t) for t in limits),
            ambient=ambient,
            joint_names=tuple(joint_names),
        )

    def arrays(self) -> dict[str, np.ndarray]:
        """Per-joint parameters as arrays ``[nj]``.

        Returns:
            ``tau_max``, ``R``, ``k_tau``, ``R_th``, ``tau_th`` and ``T_max`` by key.
        """
        m = self.motors
        return {
            "tau_max": np.asarray(self.tau_max),
            "R": np.array([x.resistance for x in m]),
            "k_tau": np.array([x.torque_per_amp for x in m]),
            "R_th": np.array([x.thermal_resistance for x in m]),
            "tau_th": np.array([x.time_constant for x in m]),
            "T_max": np.array([x.max_temperature for x in m]),
        }


def heat_weights(params: ThermalParams) -> np.ndarray:
    """Joint weights for the torque distribution that make its objective the motors' heat.

    With ``w_j^2`` proportional to the steady-state rise at the torque limit,
    ``R_th R (tau_max / k_tau)^2``, the optimised ``sum_j (w_j tau_j / tau_max_j)^2`` is
    proportional to the sum of the motors' steady-state temperature rises (use as
    ``MotionConfig(joint_weights=tuple(heat_weights(params)))``).

    Args:
        params: thermal parameters of the actuated joints (model order).

    Returns:
        ``[nj]`` weights, root-mean-square 1.
    """
    a = params.arrays()
    rise = a["R_th"] * a["R"] * (a["tau_max"] / a["k_tau"]) ** 2
    return np.sqrt(rise / rise.mean())


def copper_loss(torques: np.ndarray, params: ThermalParams) -> np.ndarray:
    """Heat ``R i^2`` dissipated in each motor, with ``i = tau / k_tau``.

    Args:
        torques: joint torques ``[..., nj]`` [N m].
        params: thermal parameters.

    Returns:
        Power ``[..., nj]`` [W].
    """
    a = params.arrays()
    current = np.asarray(torques, dtype=float) / a["k_tau"]
    return a["R"] * current**2


def steady_state_temperature(torques: np.ndarray, params: ThermalParams) -> np.ndarray:
    """Temperature each motor settles at under constant torques, ``T_amb + R_th R i^2``.

    Args:
        torques: joint torques ``[..., nj]`` [N m].
        params: thermal parameters.

    Returns:
        ``[..., nj]`` [deg C].
    """
    return params.ambient + params.arrays()["R_th"] * copper_loss(torques, params)


def simulate_temperature(
    torques: np.ndarray,
    dt: float,
    params: ThermalParams,
    initial: np.ndarray | None = None,
) -> np.ndarray:
    """Motor temperatures over a torque history (exact zero-order-hold integration).

    Sample ``k`` holds ``torques[k]`` for ``dt``; ``temps[k]`` is the temperature at the end
    of that interval, time ``(k + 1) dt``:
    ``T_{k+1} = T_ss,k + (T_k - T_ss,k) exp(-dt / tau_th)``.

    Args:
        torques: joint torques ``[N, nj]`` [N m].
        dt: sample period [s].
        params: thermal parameters of the ``nj`` joints.
        initial: temperatures at time 0 ``[nj]`` [deg C]; default the ambient temperature.

    Returns:
        ``temps [N, nj]`` [deg C].
    """
    torques = np.asarray(torques, dtype=float)
    nj = len(params.tau_max)
    if torques.ndim != 2 or torques.shape[1] != nj:
        raise ValueError(f"torques must be [N, {nj}], got {torques.shape}")
    if dt <= 0:
        raise ValueError(f"dt must be positive, got {dt}")
    decay = np.exp(-dt / params.arrays()["tau_th"])
    t_ss = steady_state_temperature(torques, params)
    temps = np.empty_like(t_ss)
    t = np.full(nj, params.ambient) if initial is None else np.asarray(initial, dtype=float).copy()
    for k in range(t_ss.shape[0]):
        t = t_ss[k] + (t - t_ss[k]) * decay
        temps[k] = t
    return temps


def session_temperature(
    stroke_torques: np.ndarray,
    dt: float,
    n_strokes: int,
    params: ThermalParams,
) -> np.ndarray:
    """Temperatures over a session that repeats one stroke's torques ``n_strokes`` times.

    Args:
        stroke_torques: joint torques of one stroke ``[N, nj]`` [N m].
        dt: sample period [s].
        n_strokes: number of strokes in the session.
        params: thermal parameters.

    Returns:
        ``temps [n_strokes * N, nj]`` [deg C] (see :func:`simulate_temperature`).
    """
    if n_strokes < 1:
        raise ValueError(f"n_strokes must be >= 1, got {n_strokes}")
    return simulate_temperature(np.tile(stroke_torques, (n_strokes, 1)), dt, params)


# --------------------------------------------------------------------------------------------
# The benefit of the torque distribution optimisation over a session (``latr robot thermal``).
# --------------------------------------------------------------------------------------------

TOOLS = ("saw", "planer")
"""Strokes :func:`compare_session` can generate (``latr.robot.motion`` heuristics)."""

WEIGHTS = ("limits", "heat")
"""Joint weightings of the optimised load: ``limits`` = sum (tau / tau_max)^2 (the load cost),
``heat`` = :func:`heat_weights` (the motors' steady-state heating)."""


class SessionComparison(NamedTuple):
    """Plain IK against IK with torque distribution optimisation over one long session.

    Attributes:
        tool: stroke used (one of :data:`TOOLS`).
        weights: joint weighting of the optimised objective (one of :data:`WEIGHTS`).
        joint_names: actuated joints ``[nj]``.
        tau_max: their torque limits ``[nj]`` [N m].
        dt: sample period [s]; one stroke lasts ``n_samples * dt``.
        n_strokes: strokes in the session.
        cost: mean load cost per stroke sample ``{"plain": float, "optimized": float}``.
        hand_error: largest hand position residual of the plan ``{variant: float}`` [m].
        stroke_tau: static torques of one stroke ``{variant: [N, nj]}`` [N m].
        temps: temperatures over the session ``{variant: [n_strokes * N, nj]}`` [deg C].
        params: thermal parameters used.
    """

    tool: str
    weights: str
    joint_names: tuple[str, ...]
    tau_max: np.ndarray
    dt: float
    n_strokes: int
    cost: dict[str, float]
    hand_error: dict[str, float]
    stroke_tau: dict[str, np.ndarray]
    temps: dict[str, np.ndarray]
    params: ThermalParams


VARIANTS = ("plain", "optimized")
"""The two motions compared: plain IK and IK with the torque distribution optimisation."""


def compare_session(
    tool: str = "saw",
    n_strokes: int = 500,
    n_samples: int = 40,
    dt: float = 0.1,
    progress: Callable[[str, int], None] | None = None,
    weights: str = "limits",
) -> SessionComparison:
    """Generate one stroke with and without the torque optimisation and heat the motors.

    Both motions come from :func:`latr.robot.motion.generate_motion` on the ``workbench`` scene
    from the ``stand`` keyframe (same stroke, same tasks; only ``optimize_torque`` differs).
    Their static joint torques (:func:`latr.robot.motion.plan_load`) are repeated ``n_strokes``
    times and fed to :func:`simulate_temperature`.

    Args:
        tool: ``"saw"`` (:func:`~latr.robot.motion.sawing_stroke`) or ``"planer"``
            (:func:`~latr.robot.motion.planing_stroke`, performed with the scene's tool).
        n_strokes: strokes in the session (500 strokes of 4 s = 33 min).
        n_samples: samples per stroke.
        dt: sample period [s].
        progress: called with the variant name and the index of each finished IK sample.
        weights: joint weighting of the optimised objective, one of :data:`WEIGHTS`.

    Returns:
        :class:`SessionComparison`.
    """
    import mujoco

    from latr.robot import humanoid, motion

    if tool not in TOOLS:
        raise ValueError(f"unknown tool {tool!r}; valid tools: {list(TOOLS)}")
    if weights not in WEIGHTS:
        raise ValueError(f"unknown weights {weights!r}; valid weights: {list(WEIGHTS)}")
    model = humanoid.load_model("workbench")
    data = mujoco.MjData(model)
    data.qpos[:] = motion.initial_qpos(model)
    mujoco.mj_kinematics(model, data)
    start = motion.tool_pose(model, data)
    stroke = motion.sawing_stroke if tool == "saw" else motion.planing_stroke
    tool_poses, f_def = stroke(start, n_samples)
    cost, error, taus, temps = {}, {}, {}, {}
    names = tuple(model.actuator(a).name for a in range(model.nu))
    params = ThermalParams.from_limits(humanoid.torque_limits(model, names), names)
    joint_weights = tuple(float(w) for w in heat_weights(params)) if weights == "heat" else None
    for variant in VARIANTS:
        config = motion.MotionConfig(
            optimize_torque=variant == "optimized", joint_weights=joint_weights
        )
        cb = None if progress is None else (lambda i, v=variant: progress(v, i))
        plan = motion.generate_motion(model, tool_poses, f_def, dt, config, progress=cb)
        load = motion.plan_load(model, plan, config)
        cost[variant] = float(load.cost.mean())
        error[variant] = float(motion.hand_residuals(model, plan).max())
        taus[variant] = load.tau
        temps[variant] = session_temperature(load.tau, dt, n_strokes, params)
    return SessionComparison(
        tool=tool,
        weights=weights,
        joint_names=params.joint_names,
        tau_max=np.asarray(params.tau_max),
        dt=dt,
        n_strokes=n_strokes,
        cost=cost,
        hand_error=error,
        stroke_tau=taus,
        temps=temps,
        params=params,
    )


def summary(result: SessionComparison) -> dict[str, Any]:
    """Numbers of a comparison, JSON-ready: peaks per joint, load cost, hottest joint.

    Returns:
        A dict with ``session_s``, ``load_cost``, ``hand_error_mm``, ``peak_temperature``
        (``{variant: {joint: deg C}}``), ``hottest`` (``{variant: [joint, deg C]}``) and
        ``mean_peak_rise`` (``{variant: K}``, mean over joints of the peak rise above ambient).
    """
    peaks = {v: result.temps[v].max(axis=0) for v in VARIANTS}
    amb = result.params.ambient
    return {
        "tool": result.tool,
        "weights": result.weights,
        "n_strokes": result.n_strokes,
        "stroke_s": result.stroke_tau["plain"].shape[0] * result.dt,
        "session_s": result.temps["plain"].shape[0] * result.dt,
        "ambient_C": amb,
        "load_cost": {v: round(result.cost[v], 5) for v in VARIANTS},
        "hand_error_mm": {v: round(1e3 * result.hand_error[v], 4) for v in VARIANTS},
        "peak_temperature": {
            v: {n: round(float(t), 2) for n, t in zip(result.joint_names, peaks[v], strict=True)}
            for v in VARIANTS
        },
        "hottest": {
            v: [result.joint_names[int(np.argmax(peaks[v]))], round(float(peaks[v].max()), 2)]
            for v in VARIANTS
        },
        "mean_peak_rise": {v: round(float((peaks[v] - amb).mean()), 3) for v in VARIANTS},
    }


def plot_session(result: SessionComparison, path: Path, n_joints: int = 4) -> None:
    """Temperature traces of the hottest joints, both variants, saved as an image.

    Args:
        result: a comparison.
        path: image file to write (PNG).
        n_joints: how many of the hottest joints (of the plain motion) to draw.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    plain, opt = result.temps["plain"], result.temps["optimized"]
    hottest = np.argsort(plain.max(axis=0))[::-1][:n_joints]
    t_min = (np.arange(plain.shape[0]) + 1) * result.dt / 60.0
    fig, ax = plt.subplots(figsize=(8, 4.5))
    for k, j in enumerate(hottest):
        color = f"C{k}"
        name = result.joint_names[j]
        ax.plot(t_min, plain[:, j], color=color, lw=1.2, label=f"{name} plain IK")
        ax.plot(t_min, opt[:, j], color=color, lw=1.2, ls="--", label=f"{name} optimised")
    ax.set_xlabel("session time [min]")
    ax.set_ylabel("motor temperature [°C]")
    objective = "" if result.weights == "limits" else f", {result.weights}-weighted"
    ax.set_title(
        f"{result.n_strokes} {result.tool} strokes: plain IK (solid) vs torque distribution "
        f"optimisation{objective} (dashed)",
        fontsize=10,
    )
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, ncol=2)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    plt.close(fig)
