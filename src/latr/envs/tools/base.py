"""What the tool environments share: per-hand target forces on :class:`~latr.robot.sim.ToolSim`.

The hacksaw (:mod:`latr.envs.tools.hacksaw`, paper IV-B) and the kanna
(:mod:`latr.envs.tools.kanna`, paper IV-C) play one offline stroke per episode on the real-time
controller while the learner changes one component of each hand's target reaction force every
20 ms frame (IV-B-1, IV-C-1: "the target reaction force of the hand and the speed of the tool
were used as in the experiment with the hacksaw"). :class:`ToolEnv` holds those mechanics: the
25 actions (pairs of per-hand steps) and their checks, :meth:`ToolEnv.step` and
:meth:`ToolEnv.step_target`, the target offset on ``F_def`` and its clamp, the state (5 features
of the last 4 frames), the cost of each frame's parts, and teaching (the controller on
``F_def`` with the teaching gains while a teacher pushes on two arm links,
:meth:`ToolEnv._run_teaching`). Each environment keeps its process model, its judge and reward,
its docs and its own error class.

The offline motion's helpers (:func:`stand_tool_pose`, :func:`frozen_plan`) and the checks of a
motion and of a config (:func:`check_motion`, :func:`check_config`) are here too.
"""

from __future__ import annotations

import math
import operator
import time
from collections.abc import Callable
from typing import Any, ClassVar, Generic, NamedTuple, Protocol, TypeVar

import gymnasium as gym
import mujoco
import numpy as np
from gymnasium import spaces
from gymnasium.error import ResetNeeded

from latr.robot import humanoid, motion
from latr.robot.control import ControllerConfig, RealTimeController
from latr.robot.sim import FrameObservation, SimConfig, ToolSim
from latr.robot.types import MotionPlan

N_FEATURES = 5
"""State features per frame (paper IV-B-1): push/pull and press reaction of each hand, tool
velocity."""

HISTORY = 4
"""Frames of state features in a state (paper IV-B-1: "the last four frames")."""

FEATURES = ("right_push", "right_press", "left_push", "left_press", "tool_velocity")
"""Names of the features of one frame, in the order of the state vector."""

Step = tuple[np.ndarray, float, bool, bool, dict[str, Any]]
"""What :meth:`ToolEnv.step` returns: state, reward, terminated, truncated, info."""


class TeachingRun(NamedTuple):
    """One episode played with the controller on ``F_def`` and a teacher's push (paper IV-B-2).

    Attributes:
        states: the learner's states ``s_0 .. s_T``, ``float32 [T + 1, 20]`` (23 with
            ``observe_plan``).
        rewards: ``r_t`` per frame ``[T]`` (frames judged expert-like).
        terminated: the robot fell after frame ``t``, or frame ``t`` ended the stroke where
            ``stroke_end_terminal`` ``[T]``.
        truncated: frame ``t`` was the stroke's last, where not ``stroke_end_terminal`` ``[T]``.
        teacher_forces: the teacher's force on each forearm (right, left), world ``[T, 2, 3]`` [N].
        infos: the environment's ``info`` of each frame.
    """

    states: np.ndarray
    rewards: np.ndarray
    terminated: np.ndarray
    truncated: np.ndarray
    teacher_forces: np.ndarray
    infos: tuple[dict[str, Any], ...]


TeacherForce = Callable[[int, np.ndarray], np.ndarray]
"""``f(frame, state) -> [2, 3]``: the teacher's force on the (right, left) forearm in the coming
frame, world axes [N], from the frame index and the learner's current 20-D state."""


def teaching_controller() -> ControllerConfig:
    """The default controller while teaching: the learning gains with a stiff press (3 kN/m)."""
    return ControllerConfig(admittance_stiffness=(200.0, 400.0, 3000.0))


class StrokeMotion(Protocol):
    """What :func:`frozen_plan` and :func:`check_motion` read of a stroke's settings."""

    @property
    def stroke_length(self) -> float: ...  # noqa: D102
    @property
    def duration(self) -> float: ...  # noqa: D102
    @property
    def n_samples(self) -> int: ...  # noqa: D102
    @property
    def press_force(self) -> float: ...  # noqa: D102
    @property
    def drive_force(self) -> float: ...  # noqa: D102
    @property
    def motion(self) -> motion.MotionConfig: ...  # noqa: D102


def check_motion(stroke: StrokeMotion, error: type[ValueError]) -> None:
    """Raise ``error`` unless lengths, duration and forces are finite, >= 0 (> 0), samples >= 4."""
    cls = type(stroke).__name__
    for name in ("stroke_length", "duration", "press_force", "drive_force"):
        value = getattr(stroke, name)
        if not (isinstance(value, int | float) and math.isfinite(value) and value >= 0):
            raise error(f"{cls}.{name} must be finite and >= 0, got {value!r}")
    if stroke.duration <= 0 or stroke.stroke_length <= 0:
        raise error(f"{cls}.duration and stroke_length must be > 0")
    if not (isinstance(stroke.n_samples, int) and stroke.n_samples >= 4):
        raise error(f"{cls}.n_samples must be an int >= 4, got {stroke.n_samples!r}")


def stand_tool_pose(scene: str) -> tuple[mujoco.MjModel, np.ndarray]:
    """The scene's model and the tool pose ``[7]`` of its ``stand`` keyframe."""
    model = humanoid.load_model(scene)
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("stand").id)
    mujoco.mj_forward(model, data)
    return model, motion.tool_pose(model, data)


def frozen_plan(
    model: mujoco.MjModel, poses: np.ndarray, f_def: np.ndarray, stroke: StrokeMotion
) -> MotionPlan:
    """:func:`latr.robot.motion.generate_motion` of the stroke's samples, its arrays read-only."""
    plan = motion.generate_motion(
        model, poses, f_def, stroke.duration / stroke.n_samples, stroke.motion
    )
    for array in (plan.qpos, plan.tool_pose, plan.hand_pos, plan.f_def):
        array.setflags(write=False)
    return plan


class ToolEnvConfig(Protocol):
    """What :class:`ToolEnv` reads of an environment's config."""

    @property
    def n_frames(self) -> int: ...  # noqa: D102
    @property
    def sim(self) -> SimConfig: ...  # noqa: D102
    @property
    def action_steps(self) -> tuple[float, ...]: ...  # noqa: D102
    @property
    def target_limits(self) -> tuple[float, float]: ...  # noqa: D102
    @property
    def teacher_bodies(self) -> tuple[str, str]: ...  # noqa: D102
    @property
    def teach_controller(self) -> ControllerConfig | None: ...  # noqa: D102
    @property
    def force_bound(self) -> float: ...  # noqa: D102
    @property
    def velocity_bound(self) -> float: ...  # noqa: D102
    @property
    def stroke_end_terminal(self) -> bool: ...  # noqa: D102
    @property
    def observe_plan(self) -> bool: ...  # noqa: D102
    @property
    def frame_dt(self) -> float: ...  # noqa: D102
    @property
    def n_actions(self) -> int: ...  # noqa: D102


class FrameConfig:
    """Properties of a tool environment's config (a mixin of the frozen config dataclasses)."""

    sim: SimConfig
    action_steps: tuple[float, ...]

    @property
    def frame_dt(self) -> float:
        """Robot time of one frame [s] (0.02)."""
        return self.sim.timestep * self.sim.frame_ticks

    @property
    def n_actions(self) -> int:
        """Actions: pairs of steps, (right, left)."""
        return len(self.action_steps) ** 2


def check_config(config: ToolEnvConfig, error: type[ValueError]) -> None:
    """Raise ``error`` on a bad ``n_frames``, ``action_steps`` or ``target_limits``."""
    if not (isinstance(config.n_frames, int) and config.n_frames >= 1):
        raise error(f"n_frames must be an int >= 1, got {config.n_frames!r}")
    steps = config.action_steps
    if len(steps) < 1 or not all(isinstance(s, int | float) and math.isfinite(s) for s in steps):
        raise error(f"action_steps must be finite numbers [N], got {steps!r}")
    for flag in ("stroke_end_terminal", "observe_plan"):
        if not isinstance(getattr(config, flag), bool):
            raise error(f"{flag} must be a bool, got {getattr(config, flag)!r}")
    lo, hi = config.target_limits
    if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
        raise error(
            f"target_limits must be (low, high), low < high [N], got {config.target_limits!r}"
        )


C = TypeVar("C", bound=ToolEnvConfig)


class ToolEnv(gym.Env[np.ndarray, np.int64], Generic[C]):
    """Base of a tool environment whose actions change per-hand target forces on ``ToolSim``.

    A subclass sets :attr:`error` (its error class) and :attr:`COST_PARTS`, makes ``config``,
    ``plan``, ``sim`` and its process model, calls :meth:`_setup` and implements
    :meth:`_start` (with :meth:`_restart_sim` and :meth:`_begin`) and :meth:`_frame` (with
    :meth:`_apply_target`, :meth:`_step_sim`, :meth:`_advance` and :meth:`_info`).
    """

    metadata: dict[str, Any] = {"render_modes": []}  # noqa: RUF012 (gymnasium's convention)
    error: ClassVar[type[ValueError]] = ValueError
    """The environment's own error class (a bad action, target or teacher force)."""
    COST_PARTS: ClassVar[tuple[str, ...]] = ()
    """Timed parts of a frame besides ``physics_control``; the first is the process model's
    tick callback."""

    config: C
    plan: MotionPlan
    sim: ToolSim

    def _check_render_mode(self, render_mode: str | None) -> None:
        if render_mode is not None:
            raise self.error(
                f"{type(self).__name__} does not render; render_mode must be None, "
                f"got {render_mode!r}"
            )
        self.render_mode = None

    def _setup(self, process_tick: Callable[[mujoco.MjModel, mujoco.MjData], None]) -> None:
        """Register the process model's and the teacher's tick callbacks; spaces and state.

        Raises:
            error: a teacher body is not in the model (the message lists the arm bodies).
        """
        c = self.config
        self._process_tick = process_tick
        self.sim.add_tick_callback(self._timed_process_tick)
        self.sim.add_tick_callback(self._teacher_tick)
        self._learn_controller = self.sim.controller
        self._teach_ctrl: RealTimeController | None = None
        rot = np.empty(9)
        mujoco.mju_quat2Mat(rot, np.asarray(self.plan.tool_pose[0, 3:], dtype=float))
        axis = rot.reshape(3, 3)[:, 0].copy()
        axis[2] = 0.0  # as the strokes: the tool's x axis on the floor
        self._stroke_dir = axis / np.linalg.norm(axis)
        self._teacher_ids = self._teacher_body_ids(c.teacher_bodies)
        self._teacher_force = np.zeros((2, 3))
        self._teaching = False

        self._steps = np.asarray(c.action_steps, dtype=float)
        self.action_space = spaces.Discrete(c.n_actions)
        bound = np.array([c.force_bound] * 4 + [c.velocity_bound], dtype=np.float32)
        high = np.tile(bound, HISTORY)
        # with observe_plan: + the target offsets on F_def (right, left) [N] and the phase
        self._plan_span = float(max(abs(v) for v in c.target_limits))
        if c.observe_plan:
            span = self._plan_span
            high = np.concatenate([high, np.array([span, span, 1.0], np.float32)])
        self.observation_space = spaces.Box(-high, high, dtype=np.float32)
        self._history = np.zeros((HISTORY, N_FEATURES), dtype=np.float32)
        self._offset = np.zeros(2)
        self._taught_offset = np.zeros(2)
        self._over = True
        self._frame_index = 0
        self._cost = dict.fromkeys(("physics_control", *self.COST_PARTS), 0.0)
        self._cost_frames = 0
        self._tick_cost = 0.0

    def replan(self, plan: MotionPlan) -> None:
        """Play ``plan`` from the next reset on (a new offline motion, e.g. for a deeper cut).

        The work piece (kerf, planed surface) stays as it is; the controllers are rebuilt on the
        new plan.

        Raises:
            error: called during an episode.
        """
        if not self._over:
            raise self.error("replan between episodes (after the episode's end), not during one")
        self.plan = plan
        self.sim.plan = plan
        self._learn_controller = RealTimeController(
            self.sim.model, plan, self.sim.config.controller
        )
        self.sim.controller = self._learn_controller
        self._teach_ctrl = None

    def _teacher_body_ids(self, names: tuple[str, str]) -> np.ndarray:
        model = self.sim.model
        ids = []
        for name in names:
            i = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, name)
            if i < 0:
                arms = sorted(
                    n
                    for n in (
                        mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, j)
                        for j in range(model.nbody)
                    )
                    if n and "arm" in n
                )
                raise self.error(f"no body {name!r} for the teacher; arm bodies: {arms}")
            ids.append(i)
        return np.array(ids)

    # ---------------------------------------------------------------- properties
    @property
    def max_episode_steps(self) -> int:
        """Frames after which the environment ends an episode itself."""
        return self.config.n_frames

    @property
    def target(self) -> np.ndarray:
        """Current target of the changed component per hand (right, left) ``[2]`` [N]."""
        return self._fdef_tool(float(self.sim.data.time))[:, self._component] + self._offset

    _component = 1
    """Column of :meth:`_fdef_tool` the actions change: 1 the press (tool z), 0 the push/pull."""

    def frame_costs(self) -> dict[str, float]:
        """Mean wall time per frame of each part since the environment was made [ms].

        (Or since :meth:`reset_frame_costs`.) ``physics_control_ms`` (controller ticks and
        ``mj_step``), one ``<part>_ms`` per :attr:`COST_PARTS` (the process model's tick
        callback first), ``total_ms``; ``frames`` = frames measured.
        """
        n = max(self._cost_frames, 1)
        out = {f"{k}_ms": 1e3 * v / n for k, v in self._cost.items()}
        out["total_ms"] = sum(out.values())
        out["frames"] = float(self._cost_frames)
        return out

    def reset_frame_costs(self) -> None:
        """Start :meth:`frame_costs` afresh (e.g. after warm-up frames)."""
        self._cost = dict.fromkeys(self._cost, 0.0)
        self._cost_frames = 0

    # ---------------------------------------------------------------- callbacks
    def _timed_process_tick(self, model: mujoco.MjModel, data: mujoco.MjData) -> None:
        t0 = time.perf_counter()
        self._process_tick(model, data)
        self._tick_cost += time.perf_counter() - t0

    def _teacher_tick(self, model: mujoco.MjModel, data: mujoco.MjData) -> None:
        if self._teaching:
            data.xfrc_applied[self._teacher_ids, :3] = self._teacher_force

    # ---------------------------------------------------------------- episode
    def _fdef_tool(self, t: float) -> np.ndarray:
        """``F_def`` at ``t`` per hand as the stroke defines it, (push/pull, press) ``[2, 2]`` [N].

        The strokes make ``F_def`` of a press along world z and a drive along the (horizontal)
        stroke direction; these are its tool-frame components for the level tool (the
        controller maps them on the tool's current axes).
        """
        f = self.sim.controller.sampler.f_def(t)
        return np.stack([f @ self._stroke_dir, f[:, 2]], axis=1)

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Start a stroke (see the class docstring, Starting State and Info).

        Returns:
            The state ``float32 [20]`` and ``info`` (``frame`` 0, ...).

        Raises:
            error: the start failed (the hacksaw: ``reward="classifier"`` and the classifier or
                its weights are missing).
        """
        super().reset(seed=seed)
        return self._start(teaching=False)

    def _start(self, teaching: bool) -> tuple[np.ndarray, dict[str, Any]]:
        """Start an episode from ``self.np_random``; ``teaching``: the controller on ``F_def``."""
        raise NotImplementedError

    def _restart_sim(self, teaching: bool) -> FrameObservation:
        """Reset the simulator (seeded from ``self.np_random``) with the episode's controller."""
        self._teaching = False
        self._teacher_force[:] = 0.0
        self.sim.controller = self._controller(teaching)
        obs = self.sim.reset(seed=int(self.np_random.integers(2**31)))
        if teaching:
            self.sim.use_default_forces()
        return obs

    def _begin(self, obs: FrameObservation) -> np.ndarray:
        """Targets at ``F_def``, frame 0, the first state (``obs``'s features four times)."""
        self._offset = np.zeros(2)
        self._taught_offset = np.zeros(2)
        self._frame_index = 0
        self._history[:] = self._features(obs)
        self._over = False
        return self._state()

    def _controller(self, teaching: bool) -> RealTimeController:
        if not teaching or self.config.teach_controller is None:
            return self._learn_controller
        if self._teach_ctrl is None:
            self._teach_ctrl = RealTimeController(
                self.sim.model, self.plan, self.config.teach_controller
            )
        return self._teach_ctrl

    # ---------------------------------------------------------------- stepping
    def step(self, action: int | np.integer) -> Step:
        """Change the targets by ``action`` and run one frame (see the class docstring).

        Raises:
            ResetNeeded: before ``reset`` or after the episode ended.
            error: an action outside ``Discrete(25)``.
        """
        self._check_running("step")
        n = self.config.n_actions
        try:
            a = operator.index(action)
        except TypeError:
            a = -1
        if isinstance(action, bool) or not 0 <= a < n:
            raise self.error(f"action must be an int in [0, {n}), got {action!r}")
        right, left = divmod(a, len(self._steps))
        return self._frame(delta=self._steps[[right, left]])

    def step_target(self, target: np.ndarray) -> Step:
        """Run one frame with the changed component's target set to ``target`` (scripted strokes).

        Args:
            target: per hand (right, left) ``[2]`` [N], clamped to ``target_limits``.
        """
        self._check_running("step_target")
        t = np.asarray(target, dtype=float)
        if t.shape != (2,) or not np.isfinite(t).all():
            raise self.error(f"target must be 2 finite forces (right, left) [N], got {target!r}")
        return self._frame(target=t)

    def _check_running(self, what: str) -> None:
        if self._over:
            raise ResetNeeded(
                f"{type(self).__name__}.{what}() called before reset() or after the episode "
                "ended (terminated or truncated); call reset() first"
            )

    def _frame(self, delta: np.ndarray | None = None, target: np.ndarray | None = None) -> Step:
        """Run one frame; with neither ``delta`` nor ``target`` the controller tracks ``F_def``."""
        raise NotImplementedError

    def _apply_target(
        self, delta: np.ndarray | None, target: np.ndarray | None
    ) -> tuple[np.ndarray, bool]:
        """Set the frame's targets (``F_def`` read at the frame's middle); ``(target, clamped)``.

        The changed component's target moves by ``delta`` or is set to ``target`` per hand
        [N], clamped to ``target_limits``; with neither, the controller tracks ``F_def``
        (teaching) and the target reported is ``F_def``'s.
        """
        c, sim = self.config, self.sim
        fdef = self._fdef_tool(float(sim.data.time) + 0.5 * c.frame_dt)
        lo, hi = c.target_limits
        if delta is None and target is None:  # teaching: the controller tracks F_def
            return fdef[:, self._component].copy(), False
        if target is not None:
            wanted = target
        else:
            assert delta is not None
            wanted = fdef[:, self._component] + self._offset + delta
        target = np.clip(wanted, lo, hi)
        clamped = bool(np.any(target != wanted))
        self._offset = target - fdef[:, self._component]
        f_ref = fdef.copy()
        f_ref[:, self._component] = target
        sim.set_target_forces(f_ref)
        return target, clamped

    def _step_sim(self) -> FrameObservation:
        """Simulate one frame; its physics/control and process-model wall times are counted."""
        self._tick_cost = 0.0
        t0 = time.perf_counter()
        obs = self.sim.step_frame()
        t1 = time.perf_counter()
        self._cost["physics_control"] += (t1 - t0) - self._tick_cost
        self._cost[self.COST_PARTS[0]] += self._tick_cost
        self._cost_frames += 1
        return obs

    def _advance(self, obs: FrameObservation) -> tuple[bool, bool]:
        """Count the frame and push its features into the state; ``(terminated, truncated)``.

        Terminated: the robot fell, or frame ``n_frames`` where ``stroke_end_terminal`` (the
        stroke is the task: nothing follows it). Truncated: frame ``n_frames`` otherwise (the
        learner bootstraps from the state after it, as if the work went on). Either ends the
        episode.
        """
        fell = bool(obs.fallen)
        self._frame_index += 1
        self._history = np.roll(self._history, -1, axis=0)
        self._history[-1] = self._features(obs)
        if self._teaching and self.config.observe_plan:
            # the controller tracks F_def: the state's offsets (observe_plan) read the measured
            # deviation from it, the offset the learner would have commanded for that press
            fdef = self._fdef_tool(float(self.sim.data.time))[:, self._component]
            self._taught_offset = obs.hand_force[:, self._component] - fdef
        end = self._frame_index >= self.config.n_frames
        terminated = fell or (end and self.config.stroke_end_terminal)
        truncated = end and not terminated
        if terminated or truncated:
            self._over = True
        return terminated, truncated

    def _info(
        self, target: np.ndarray, clamped: bool, fell: bool, **entries: Any
    ) -> dict[str, Any]:
        """A frame's ``info``: ``frame``, ``target``, ``clamped``, the ``entries``, then ``fell``.

        ``fall_reason`` last; the environment adds the episode's entries at its end.
        """
        return {
            "frame": self._frame_index,
            "target": target.copy(),
            "clamped": clamped,
            **entries,
            "fell": fell,
            "fall_reason": self.sim.fall_reason,
        }

    def _features(self, obs: FrameObservation) -> np.ndarray:
        c = self.config
        f = obs.hand_force  # [2, 2]: (right, left) x (push/pull, press)
        x = np.array([f[0, 0], f[0, 1], f[1, 0], f[1, 1], obs.tool_velocity], dtype=np.float32)
        bound = np.array([c.force_bound] * 4 + [c.velocity_bound], dtype=np.float32)
        return np.clip(x, -bound, bound)

    def _state(self) -> np.ndarray:
        state = self._history.reshape(-1).copy()
        if not self.config.observe_plan:
            return state
        span = self._plan_span
        offset = self._taught_offset if self._teaching else self._offset
        plan = np.array(
            [*np.clip(offset, -span, span), self._frame_index / self.config.n_frames],
            np.float32,
        )
        return np.concatenate([state, plan])

    # ---------------------------------------------------------------- teaching
    def _run_teaching(self, teacher_force: TeacherForce, seed: int | None = None) -> TeachingRun:
        """Play one episode on ``F_def`` while ``teacher_force`` pushes on ``teacher_bodies``.

        The force acts through ``xfrc_applied`` at the bodies' centres of mass, every tick of
        the frame; afterwards the environment needs a reset.

        Raises:
            error: a teacher force that is not finite ``[2, 3]``.
        """
        gym.Env.reset(self, seed=seed)
        state, _ = self._start(teaching=True)
        states, rewards, terms, truncs, forces, infos = [state], [], [], [], [], []
        try:
            for k in range(self.config.n_frames):
                f = np.asarray(teacher_force(k, states[-1].copy()), dtype=float)
                if f.shape != (2, 3) or not np.isfinite(f).all():
                    raise self.error(
                        f"the teacher's force must be finite [2, 3] (right, left) x (x, y, z) "
                        f"[N], got {f!r}"
                    )
                self._teacher_force[:] = f
                self._teaching = True
                state, reward, term, trunc, info = self._frame(None)
                states.append(state)
                rewards.append(reward)
                terms.append(term)
                truncs.append(trunc)
                forces.append(f)
                infos.append(info)
                if term or trunc:
                    break
        finally:
            self._teaching = False
            self._teacher_force[:] = 0.0
            self.sim.data.xfrc_applied[self._teacher_ids, :] = 0.0
            self._over = True
        return TeachingRun(
            states=np.array(states, dtype=np.float32),
            rewards=np.array(rewards, dtype=float),
            terminated=np.array(terms, dtype=bool),
            truncated=np.array(truncs, dtype=bool),
            teacher_forces=np.array(forces, dtype=float).reshape(-1, 2, 3),
            infos=tuple(infos),
        )


__all__ = [
    "FEATURES",
    "HISTORY",
    "N_FEATURES",
    "FrameConfig",
    "Step",
    "StrokeMotion",
    "TeacherForce",
    "TeachingRun",
    "ToolEnv",
    "ToolEnvConfig",
    "check_config",
    "check_motion",
    "frozen_plan",
    "stand_tool_pose",
    "teaching_controller",
]
