"""The Japanese planer (kanna) task of paper IV-C on the simulated humanoid: one stroke per episode.

One episode is one planing stroke: the offline motion (:func:`latr.robot.motion.planing_stroke`,
its pressed pull of 12 cm towards the body, + :func:`latr.robot.motion.generate_motion`) is
played by the real-time controller (:class:`latr.robot.sim.ToolSim` on the ``planer`` scene,
20 ms frames of ten 2 ms ticks) while the learner changes the target press of each hand every
frame. The shaving process (:class:`latr.robot.processes.planer.PlanerProcess`) runs as a tick
callback: its forces reach the wrist sensors and it lowers the board's edge.

State and action are the hacksaw's (paper IV-C-1: "the target reaction force of the hand and
the speed of the tool were used as in the experiment with the hacksaw"): the 5 features
(push/pull and press reaction per hand, tool velocity) of the last 4 frames, and 25 actions,
pairs of per-hand changes of the press target in {+1, +0.5, 0, -0.5, -1} N.

Reward (paper IV-C-1: "The reward is 1 if the robot can handle the planer correctly and -1 if it
fails"): one verdict per stroke, given at the episode's last frame (``+1`` success, ``-1``
failure, also on a fall); 0 on every other frame. The paper's judge is a human expert watching
the whole stroke, so the verdict exists only when the stroke is over; spreading it over the
frames would invent a per-frame judgement the paper does not have. The judge here is a simulated
expert (:class:`ExpertConfig`) reading the shaving's ground truth (:class:`PlanerSummary`):
continuous shaving over most of the stroke, thickness within a band, little skipping, no dig-in
(and, against the grain, little tear-out).

Choices the paper leaves open (all in :class:`KannaConfig`):

- **The stroke** (:class:`KannaMotion`): the pull only (the lifted return of
  :func:`~latr.robot.motion.planing_stroke` is not part of the episode: every episode starts at
  the stroke's start), 12 cm in 1.2 s (60 frames), the sole level on the board's edge.
- **Which force the actions change**: the press (tool z) of each hand, as an offset on
  ``F_def`` (a light 4 N per hand, paper II-A: approximate, "not appropriate for actually
  using a tool"); the pull follows ``F_def``. Targets clamped to ``target_limits`` (0-40 N).
- **The board**: unplaned at every reset (``keep_board=False``), so seeded episodes repeat.

Teaching (paper IV-C-1, Fig. 10: "the teaching of the planer operation was performed by the
human holding the upper arm of the robot and correcting the force to apply while the robot was
operating the planer"): :meth:`KannaEnv.run_teaching` plays an episode with the controller on
``F_def`` while a teacher pushes on each upper arm (``teacher_bodies``).
"""

from __future__ import annotations

import math
import operator
import time
from dataclasses import dataclass, field
from functools import lru_cache
from typing import Any, NamedTuple

import gymnasium as gym
import mujoco
import numpy as np
from gymnasium import spaces
from gymnasium.error import ResetNeeded

from latr.envs.tools.hacksaw import (
    FEATURES,
    HISTORY,
    N_FEATURES,
    TeacherForce,
    TeachingRun,
)
from latr.robot import humanoid, motion
from latr.robot.control import ControllerConfig, RealTimeController
from latr.robot.processes.planer import (
    PlanerConfig,
    PlanerProcess,
    PlanerRegime,
    PlanerSummary,
)
from latr.robot.sim import FrameObservation, SimConfig, ToolSim
from latr.robot.types import MotionPlan

REGIMES = tuple(r.name.lower() for r in PlanerRegime)
"""Names of the shaving regimes (:class:`~latr.robot.processes.planer.PlanerRegime`), by value."""


class KannaError(ValueError):
    """A bad kanna configuration or a misuse of the environment."""


@dataclass(frozen=True)
class KannaMotion:
    """The offline motion of one planing stroke (paper II-A, IV-C): the pull and ``F_def``.

    :func:`latr.robot.motion.planing_stroke` from the tool pose of the ``planer`` scene's
    ``stand`` keyframe, levelled (yaw kept) and set on the board's edge; its pull part (the first
    ``n_samples`` samples and the pull's end), then :func:`latr.robot.motion.generate_motion`.
    """

    stroke_length: float = 0.12
    """Pull length L [m] (:func:`~latr.robot.motion.planing_stroke`'s default)."""
    duration: float = 1.2
    """The pull [s]: 60 frames of 20 ms (0.1 m/s mean, 0.16 m/s peak)."""
    n_samples: int = 30
    """Samples of the pull (the plan has one more, its end), 40 ms apart."""
    press_force: float = 8.0
    """Total heuristic press reaction of ``F_def`` [N] (4 N per hand, light as the hacksaw's:
    the kanna skips at it, so there is something to learn and to teach)."""
    drive_force: float = 20.0
    """Peak total pull resistance of ``F_def`` along the sole [N] (the push/pull target)."""
    motion: motion.MotionConfig = field(default_factory=motion.MotionConfig)
    """Settings of the full-body IK and torque distribution."""

    def __post_init__(self) -> None:
        for name in ("stroke_length", "duration", "press_force", "drive_force"):
            value = getattr(self, name)
            if not (isinstance(value, int | float) and math.isfinite(value) and value >= 0):
                raise KannaError(f"KannaMotion.{name} must be finite and >= 0, got {value!r}")
        if self.duration <= 0 or self.stroke_length <= 0:
            raise KannaError("KannaMotion.duration and stroke_length must be > 0")
        if not (isinstance(self.n_samples, int) and self.n_samples >= 4):
            raise KannaError(f"KannaMotion.n_samples must be an int >= 4, got {self.n_samples!r}")


@lru_cache(maxsize=8)
def stroke_plan(
    stroke: KannaMotion, scene: str = "planer", board_top: float | None = None
) -> MotionPlan:
    """The motion of one pull, generated once per ``(stroke, scene, board_top)`` in the process.

    Args:
        stroke: the stroke.
        scene: a scene with a kanna (``planer``).
        board_top: world height of the board's edge [m] (the sole's height); None: the
            default :class:`PlanerConfig`'s.

    Raises:
        latr.robot.motion.MotionError: the stroke is beyond the robot.
    """
    model = humanoid.load_model(scene)
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("stand").id)
    mujoco.mj_forward(model, data)
    start = motion.tool_pose(model, data)
    rot = np.empty(9)
    mujoco.mju_quat2Mat(rot, start[3:])
    yaw = math.atan2(rot[3], rot[0])
    start[3:] = (math.cos(0.5 * yaw), 0.0, 0.0, math.sin(0.5 * yaw))  # the sole level
    start[2] = PlanerConfig().board_top if board_top is None else board_top
    n = stroke.n_samples
    poses, f_def = motion.planing_stroke(
        start,
        n_samples=2 * n,
        stroke_length=stroke.stroke_length,
        press_force=stroke.press_force,
        drive_force=stroke.drive_force,
        pull_fraction=0.5,
    )
    poses = poses[: n + 1].copy()  # the pull and its end (the return's first sample, at -L)
    f_def = f_def[: n + 1].copy()
    f_def[n, :, 2] = f_def[0, :, 2]  # still pressed at the pull's end
    plan = motion.generate_motion(
        model, poses, f_def, stroke.duration / stroke.n_samples, stroke.motion
    )
    for array in (plan.qpos, plan.tool_pose, plan.hand_pos, plan.f_def):
        array.setflags(write=False)
    return plan


@dataclass(frozen=True)
class ExpertConfig:
    """The simulated expert's criterion of a stroke handled correctly (paper IV-C-1).

    A stroke succeeds when, from the shaving's ground truth (:class:`PlanerSummary`), (1) the
    mouth shaved over at least ``min_shaving_fraction`` of the planned pull (a stalled or
    skipping stroke shaves less); (2) at most ``max_skip_share`` of the pulled ticks over the
    board skipped (chatter: the shaving breaks off); (3) the mean shaving thickness lies in
    ``thickness_band``; (4) at most ``max_dig_share`` of them dug in; (5) at most
    ``max_tear_share`` tore out; and the robot did not fall.
    """

    min_shaving_fraction: float = 0.6
    """Shaved length per planned pull length [-] (7.2 cm of the 12 cm pull; the speed ramps at
    the pull's ends do not cut, the best strokes shave about 9 cm)."""
    max_skip_share: float = 0.2
    """Largest share of the pulled ticks in which the blade skipped [-]."""
    thickness_band: tuple[float, float] = (15e-6, 55e-6)
    """Mean shaving thickness of a good stroke [m]: the blade's 40 um protrusion within
    -25 um / +15 um (a thin, unbroken finishing shaving)."""
    max_dig_share: float = 0.02
    """Largest share of the pulled ticks digging in [-] (a transient of a few ticks)."""
    max_tear_share: float = 0.1
    """Largest share of the pulled ticks tearing out [-] (against the grain)."""

    def __post_init__(self) -> None:
        lo, hi = self.thickness_band
        if not (0 <= lo < hi):
            raise KannaError(
                "ExpertConfig.thickness_band must be (low, high), 0 <= low < high [m], "
                f"got {self.thickness_band!r}"
            )
        for name in (
            "min_shaving_fraction",
            "max_skip_share",
            "max_dig_share",
            "max_tear_share",
        ):
            value = getattr(self, name)
            if not (isinstance(value, int | float) and 0.0 <= value <= 1.0):
                raise KannaError(f"ExpertConfig.{name} must lie in [0, 1], got {value!r}")


class StrokeVerdict(NamedTuple):
    """The simulated expert's verdict of a stroke (:func:`expert_verdict`).

    Attributes:
        success: the stroke was handled correctly.
        failures: the criteria it missed (empty on success): ``fell``, ``short``, ``skip``,
            ``thin``, ``thick``, ``dig``, ``tear``.
    """

    success: bool
    failures: tuple[str, ...]


def expert_verdict(
    summary: PlanerSummary, expert: ExpertConfig, stroke_length: float, fell: bool = False
) -> StrokeVerdict:
    """Judge a stroke from its ground truth (see :class:`ExpertConfig`)."""
    failures = []
    if fell:
        failures.append("fell")
    if summary.shaving_length < expert.min_shaving_fraction * stroke_length:
        failures.append("short")
    if summary.skip_share > expert.max_skip_share:
        failures.append("skip")
    lo, hi = expert.thickness_band
    if summary.mean_thickness < lo:
        failures.append("thin")
    if summary.mean_thickness > hi:
        failures.append("thick")
    if summary.dig_share > expert.max_dig_share:
        failures.append("dig")
    if summary.tear_share > expert.max_tear_share:
        failures.append("tear")
    return StrokeVerdict(not failures, tuple(failures))


def _teach_controller() -> ControllerConfig:
    return ControllerConfig(admittance_stiffness=(200.0, 400.0, 3000.0))


@dataclass(frozen=True)
class KannaConfig:
    """Everything the kanna environment needs; the choices the paper leaves open are here."""

    n_frames: int = 60
    """Learning frames per episode (one pull of ``stroke.duration`` = 1.2 s)."""
    stroke: KannaMotion = field(default_factory=KannaMotion)
    """The offline motion (pull, ``F_def``)."""
    sim: SimConfig = field(default_factory=lambda: SimConfig(scene="planer"))
    """Frame simulator on the ``planer`` scene: 2 ms ticks, 20 ms frames, gains, falls."""
    planer: PlanerConfig = field(default_factory=PlanerConfig)
    """The shaving process (kanna, wood, grain, contact)."""
    expert: ExpertConfig = field(default_factory=ExpertConfig)
    """The simulated expert's criterion."""
    action_steps: tuple[float, ...] = (1.0, 0.5, 0.0, -0.5, -1.0)
    """Changes of a hand's press target per frame [N] (the hacksaw's, paper IV-B-1/IV-C-1)."""
    target_limits: tuple[float, float] = (0.0, 40.0)
    """Clamp of each hand's press target [N] (no pull off the board; two thirds of the
    controller's 60 N limit per hand)."""
    keep_board: bool = False
    """Keep the planed board from episode to episode (False: unplaned at every reset)."""
    reward_success: float = 1.0
    """Reward at the last frame of a stroke handled correctly (paper IV-C-1: 1)."""
    reward_failure: float = -1.0
    """Reward at the last frame of a failed stroke, a fall included (paper IV-C-1: -1)."""
    teacher_bodies: tuple[str, str] = ("rarm_link2", "larm_link2")
    """Bodies a teacher pushes on (right, left): the upper arms (paper IV-C-1, Fig. 10)."""
    teach_controller: ControllerConfig | None = field(default_factory=_teach_controller)
    """Controller while teaching; None: the learning one. Default: as the hacksaw's, a stiff
    press impedance (3 kN/m), so that the teacher's push reaches the board."""
    force_bound: float = 200.0
    """Bound of the force features in the observation space [N] (values are clipped)."""
    velocity_bound: float = 2.0
    """Bound of the velocity feature in the observation space [m/s] (values are clipped)."""

    def __post_init__(self) -> None:
        if not (isinstance(self.n_frames, int) and self.n_frames >= 1):
            raise KannaError(f"n_frames must be an int >= 1, got {self.n_frames!r}")
        steps = self.action_steps
        if len(steps) < 1 or not all(
            isinstance(s, int | float) and math.isfinite(s) for s in steps
        ):
            raise KannaError(f"action_steps must be finite numbers [N], got {steps!r}")
        lo, hi = self.target_limits
        if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
            raise KannaError(
                f"target_limits must be (low, high), low < high [N], got {self.target_limits!r}"
            )
        if not (math.isfinite(self.reward_success) and math.isfinite(self.reward_failure)):
            raise KannaError("reward_success and reward_failure must be finite")
        if self.reward_success <= self.reward_failure:
            raise KannaError(
                f"reward_success ({self.reward_success}) must exceed reward_failure "
                f"({self.reward_failure})"
            )
        if self.sim.scene != "planer":
            raise KannaError(f"the kanna needs the 'planer' scene, got {self.sim.scene!r}")
        if not (self.force_bound > 0 and self.velocity_bound > 0):
            raise KannaError("force_bound and velocity_bound must be > 0")

    @property
    def frame_dt(self) -> float:
        """Robot time of one frame [s] (0.02)."""
        return self.sim.timestep * self.sim.frame_ticks

    @property
    def n_actions(self) -> int:
        """Actions: pairs of steps, (right, left)."""
        return len(self.action_steps) ** 2


class KannaEnv(gym.Env[np.ndarray, np.int64]):
    """A humanoid planes the edge of a board with a kanna, one pull per episode (paper IV-C).

    ## Description
    The robot stands at a bench holding a kanna with both hands (right at the tail, left near
    the head), its sole on the edge of a 12 mm board. The offline motion pulls it 12 cm towards
    the body in 1.2 s (60 frames of 20 ms); the real-time controller realises a target reaction
    force per hand by impedance control and keeps the robot balanced. The learner sets the target
    press of each hand. Too little press at the head and the pull lifts it: the blade skips and
    chatters; too much press, and the sole's friction and the thicker chip stall the pull; in
    between, with the head pressed more than the tail, the kanna takes a continuous shaving.

    ## Action Space
    ``Discrete(25)``: ``a = 5 i_right + i_left``; hand ``h``'s press target changes by
    ``action_steps[i_h]`` (+1, +0.5, 0, -0.5, -1 N) before the frame. Action 12 keeps both.
    The targets start at ``F_def`` (4 N per hand) and are clamped to ``target_limits``.

    ## Observation Space
    ``Box(20,)``, ``float32``: the 5 features of the last 4 frames, oldest first (as the
    hacksaw's, :data:`latr.envs.tools.hacksaw.FEATURES`):

    | ``j`` | feature                                                     | unit | bound |
    |-------|-------------------------------------------------------------|------|-------|
    | 0     | right hand reaction along the sole (tool x, + towards head) | N    | ±200  |
    | 1     | right hand press reaction (tool z)                          | N    | ±200  |
    | 2     | left hand reaction along the sole                           | N    | ±200  |
    | 3     | left hand press reaction                                    | N    | ±200  |
    | 4     | tool velocity along the sole (- = pull, the cut)            | m/s  | ±2    |

    ## Rewards
    0 on every frame but the episode's last; there ``reward_success`` (+1) if the simulated
    expert (:class:`ExpertConfig`) judges the stroke handled correctly, else
    ``reward_failure`` (-1), also when the robot falls (paper IV-C-1). ``info`` carries the
    terms ``reward_verdict`` (that value on the last frame, else 0); they sum to the reward.

    ## Starting State
    The plan's first posture, settled for 0.3 s under the controller tracking ``F_def``; the
    press targets at ``F_def``; the board unplaned (``keep_board``: as left). The first state
    repeats the features at rest four times.

    ## Episode End
    1. Termination: the robot falls; the stroke has failed (``reward_failure``).
    2. Truncation: frame ``n_frames`` (60), the pull's end. The environment counts its own
       frames (no ``TimeLimit``).

    ## Info
    Every frame: ``frame``, ``target`` (press target per hand [N]), ``clamped``, ``chip`` (mean
    chip of the frame's cutting ticks [m]), ``speed`` [m/s], ``regimes`` (share of the frame's
    ticks per regime), ``reward_verdict``, ``fell``, ``fall_reason``. At the end also
    ``stroke`` (the ground truth: ``shaving_length`` [m], ``longest_shaving`` [m],
    ``mean_thickness`` [m], ``max_thickness`` [m], ``skip_share``, ``dig_share``,
    ``tear_share``, ``dug_in``, ``pulled_length`` [m], ``removed_volume`` [m^3], ``regimes``,
    ``surface`` (the board's edge height per bin [m]), ``frames``, ``fell``), ``failures``
    (the missed criteria) and ``is_success``.
    """

    metadata: dict[str, Any] = {"render_modes": []}  # noqa: RUF012 (gymnasium's convention)

    def __init__(self, config: KannaConfig | None = None, render_mode: str | None = None) -> None:
        if render_mode is not None:
            raise KannaError(
                f"KannaEnv does not render; render_mode must be None, got {render_mode!r}"
            )
        self.config = c = config if config is not None else KannaConfig()
        self.render_mode = None
        self.plan = stroke_plan(c.stroke, c.sim.scene, c.planer.board_top)
        self.sim = ToolSim(c.sim, plan=self.plan)
        self.kanna = PlanerProcess(c.planer)
        self.kanna.bind(self.sim.model)
        self.sim.add_tick_callback(self._kanna_tick)
        self.sim.add_tick_callback(self._teacher_tick)
        self._learn_controller = self.sim.controller
        self._teach_ctrl: RealTimeController | None = None
        rot = np.empty(9)
        mujoco.mju_quat2Mat(rot, np.asarray(self.plan.tool_pose[0, 3:], dtype=float))
        axis = rot.reshape(3, 3)[:, 0].copy()
        axis[2] = 0.0
        self._stroke_dir = axis / np.linalg.norm(axis)
        model = self.sim.model
        ids = []
        for name in c.teacher_bodies:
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
                raise KannaError(f"no body {name!r} for the teacher; arm bodies: {arms}")
            ids.append(i)
        self._teacher_ids = np.array(ids)
        self._teacher_force = np.zeros((2, 3))
        self._teaching = False

        self._steps = np.asarray(c.action_steps, dtype=float)
        self.action_space = spaces.Discrete(c.n_actions)
        bound = np.array([c.force_bound] * 4 + [c.velocity_bound], dtype=np.float32)
        self.observation_space = spaces.Box(
            -np.tile(bound, HISTORY), np.tile(bound, HISTORY), dtype=np.float32
        )
        self._history = np.zeros((HISTORY, N_FEATURES), dtype=np.float32)
        self._offset = np.zeros(2)
        self._over = True
        self._frame_index = 0
        self._volume0 = 0.0
        self._cost = dict.fromkeys(("physics_control", "planer"), 0.0)
        self._cost_frames = 0
        self._tick_cost = 0.0

    # ---------------------------------------------------------------- properties
    @property
    def max_episode_steps(self) -> int:
        """Frames after which the environment truncates an episode itself."""
        return self.config.n_frames

    @property
    def target(self) -> np.ndarray:
        """Current press target per hand (right, left) ``[2]`` [N]."""
        return self._fdef_tool(float(self.sim.data.time))[:, 1] + self._offset

    def frame_costs(self) -> dict[str, float]:
        """Mean wall time per frame since the environment was made (or :meth:`reset_frame_costs`).

        ``physics_control_ms`` (controller ticks and ``mj_step``), ``planer_ms`` (the process
        model's tick callback), ``total_ms``; ``frames`` = frames measured.
        """
        n = max(self._cost_frames, 1)
        out = {f"{k}_ms": 1e3 * v / n for k, v in self._cost.items()}
        out["total_ms"] = sum(out.values())
        out["frames"] = float(self._cost_frames)
        return out

    def reset_frame_costs(self) -> None:
        """Start :meth:`frame_costs` afresh."""
        self._cost = dict.fromkeys(self._cost, 0.0)
        self._cost_frames = 0

    # ---------------------------------------------------------------- callbacks
    def _kanna_tick(self, model: mujoco.MjModel, data: mujoco.MjData) -> None:
        t0 = time.perf_counter()
        self.kanna.tick(model, data)
        self._tick_cost += time.perf_counter() - t0

    def _teacher_tick(self, model: mujoco.MjModel, data: mujoco.MjData) -> None:
        if self._teaching:
            data.xfrc_applied[self._teacher_ids, :3] = self._teacher_force

    # ---------------------------------------------------------------- episode
    def _fdef_tool(self, t: float) -> np.ndarray:
        """``F_def`` at ``t`` per hand, (push/pull, press) ``[2, 2]`` [N] (the level sole's)."""
        f = self.sim.controller.sampler.f_def(t)
        return np.stack([f @ self._stroke_dir, f[:, 2]], axis=1)

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Start a stroke (see the class docstring, Starting State).

        Returns:
            The state ``float32 [20]`` and ``info`` (``frame`` 0, ``removed_volume``).
        """
        super().reset(seed=seed)
        return self._start(teaching=False)

    def _start(self, teaching: bool) -> tuple[np.ndarray, dict[str, Any]]:
        c = self.config
        self.kanna.reset(keep_board=c.keep_board)  # before ToolSim.reset
        self._teaching = False
        self._teacher_force[:] = 0.0
        self.sim.controller = self._controller(teaching)
        obs = self.sim.reset(seed=int(self.np_random.integers(2**31)))
        if teaching:
            self.sim.use_default_forces()
        self.kanna.trace_start()
        self._volume0 = self.kanna.removed_volume
        self._offset = np.zeros(2)
        self._frame_index = 0
        self._history[:] = self._features(obs)
        self._over = False
        return self._state(), {"frame": 0, "removed_volume": self._volume0}

    def _controller(self, teaching: bool) -> RealTimeController:
        if not teaching or self.config.teach_controller is None:
            return self._learn_controller
        if self._teach_ctrl is None:
            self._teach_ctrl = RealTimeController(
                self.sim.model, self.plan, self.config.teach_controller
            )
        return self._teach_ctrl

    def step(
        self, action: int | np.integer
    ) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        """Change the press targets by ``action`` and run one frame.

        Raises:
            ResetNeeded: before ``reset`` or after the episode ended.
            KannaError: an action outside ``Discrete(25)``.
        """
        self._check_running("step")
        n = self.config.n_actions
        try:
            a = operator.index(action)
        except TypeError:
            a = -1
        if isinstance(action, bool) or not 0 <= a < n:
            raise KannaError(f"action must be an int in [0, {n}), got {action!r}")
        right, left = divmod(a, len(self._steps))
        return self._frame(delta=self._steps[[right, left]])

    def step_target(
        self, target: np.ndarray
    ) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        """Run one frame with the press targets set to ``target`` (scripted strokes).

        Args:
            target: per hand (right, left) ``[2]`` [N], clamped to ``target_limits``.
        """
        self._check_running("step_target")
        t = np.asarray(target, dtype=float)
        if t.shape != (2,) or not np.isfinite(t).all():
            raise KannaError(f"target must be 2 finite forces (right, left) [N], got {target!r}")
        return self._frame(target=t)

    def _check_running(self, what: str) -> None:
        if self._over:
            raise ResetNeeded(
                f"KannaEnv.{what}() called before reset() or after the episode ended "
                "(terminated or truncated); call reset() first"
            )

    def _frame(
        self, delta: np.ndarray | None = None, target: np.ndarray | None = None
    ) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        """Run one frame; with neither ``delta`` nor ``target`` the controller tracks ``F_def``."""
        c, sim = self.config, self.sim
        fdef = self._fdef_tool(float(sim.data.time) + 0.5 * c.frame_dt)
        lo, hi = c.target_limits
        if delta is None and target is None:  # teaching: the controller tracks F_def
            target = fdef[:, 1].copy()
            clamped = False
        else:
            if target is not None:
                wanted = target
            else:
                assert delta is not None
                wanted = fdef[:, 1] + self._offset + delta
            target = np.clip(wanted, lo, hi)
            clamped = bool(np.any(target != wanted))
            self._offset = target - fdef[:, 1]
            f_ref = fdef.copy()
            f_ref[:, 1] = target
            sim.set_target_forces(f_ref)
        n0 = self.kanna.ticks
        self._tick_cost = 0.0
        t0 = time.perf_counter()
        obs = sim.step_frame()
        t1 = time.perf_counter()
        self._cost["physics_control"] += (t1 - t0) - self._tick_cost
        self._cost["planer"] += self._tick_cost
        self._cost_frames += 1
        trace = self.kanna.trace()
        regimes, chips = trace.regime[n0:], trace.chip[n0:]
        speeds = np.abs(trace.velocity[n0:])
        shares = np.bincount(regimes, minlength=len(REGIMES))[: len(REGIMES)] / max(len(regimes), 1)
        cutting = chips > 0
        fell = bool(obs.fallen)
        self._frame_index += 1
        self._history = np.roll(self._history, -1, axis=0)
        self._history[-1] = self._features(obs)
        terminated = fell
        truncated = not fell and self._frame_index >= c.n_frames
        info: dict[str, Any] = {
            "frame": self._frame_index,
            "target": target.copy(),
            "clamped": clamped,
            "chip": float(chips[cutting].mean()) if cutting.any() else 0.0,
            "speed": float(speeds.mean()) if speeds.size else 0.0,
            "regimes": dict(zip(REGIMES, shares.tolist(), strict=True)),
            "reward_verdict": 0.0,
            "fell": fell,
            "fall_reason": sim.fall_reason,
        }
        reward = 0.0
        if terminated or truncated:
            self._over = True
            summary = self.kanna.summary()
            verdict = expert_verdict(summary, c.expert, c.stroke.stroke_length, fell)
            reward = c.reward_success if verdict.success else c.reward_failure
            stroke = summary._asdict()
            stroke["removed_volume"] = self.kanna.removed_volume - self._volume0
            stroke["regimes"] = dict(zip(REGIMES, summary.regimes.tolist(), strict=True))
            stroke["surface"] = self.kanna.surface.copy()
            stroke["frames"] = self._frame_index
            stroke["fell"] = fell
            info["stroke"] = stroke
            info["failures"] = verdict.failures
            info["is_success"] = verdict.success
            info["reward_verdict"] = reward
        return self._state(), reward, terminated, truncated, info

    def _features(self, obs: FrameObservation) -> np.ndarray:
        c = self.config
        f = obs.hand_force  # [2, 2]: (right, left) x (push/pull, press)
        x = np.array([f[0, 0], f[0, 1], f[1, 0], f[1, 1], obs.tool_velocity], dtype=np.float32)
        bound = np.array([c.force_bound] * 4 + [c.velocity_bound], dtype=np.float32)
        return np.clip(x, -bound, bound)

    def _state(self) -> np.ndarray:
        return self._history.reshape(-1).copy()

    # ---------------------------------------------------------------- teaching
    def run_teaching(self, teacher_force: TeacherForce, seed: int | None = None) -> TeachingRun:
        """Play one stroke on ``F_def`` while a teacher pushes on the upper arms (paper IV-C-1).

        The controller tracks the plan's ``F_def`` (:meth:`ToolSim.use_default_forces`, paper
        II-C) with the gains of ``teach_controller``; the teacher's force acts on
        ``teacher_bodies`` (the upper arms, Fig. 10: "the human holding the upper arm of the
        robot and correcting the force") through ``xfrc_applied`` at their centres of mass,
        every tick. The wrist sensors measure the resultant on the tool, which the states
        show. The episode is a normal one (reward at its end, ``info``); afterwards the
        environment needs a reset.

        Args:
            teacher_force: ``f(frame, state) -> [2, 3]`` world force on the (right, left) upper
                arm [N].
            seed: as for :meth:`reset`.

        Returns:
            :class:`~latr.envs.tools.hacksaw.TeachingRun`.

        Raises:
            KannaError: a teacher force that is not finite ``[2, 3]``.
        """
        gym.Env.reset(self, seed=seed)
        state, _ = self._start(teaching=True)
        states, rewards, terms, truncs, forces, infos = [state], [], [], [], [], []
        try:
            for k in range(self.config.n_frames):
                f = np.asarray(teacher_force(k, states[-1].copy()), dtype=float)
                if f.shape != (2, 3) or not np.isfinite(f).all():
                    raise KannaError(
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
    "REGIMES",
    "ExpertConfig",
    "KannaConfig",
    "KannaEnv",
    "KannaError",
    "KannaMotion",
    "StrokeVerdict",
    "expert_verdict",
    "stroke_plan",
]
