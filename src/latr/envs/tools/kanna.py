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
``F_def`` while a teacher pushes on each arm (``teacher_bodies``). **Choice: the forearms, not the
upper arms.** On this robot a push on the upper arm goes into the stiff shoulder servos and the
torso, not the wrists (measured, seed 0, push ramped in over 10 frames, mean wrist press from
frame 11, at rest 8.6 / 4.6 N right / left): 40 N down on each upper arm changes the press by
less than 0.2 N, 10 N forward raises the left press to 7.0 N, and 20 N forward topples the
robot, whose balance is feed-forward only. The teacher therefore pushes on the forearms, which
are still between the body and the wrist sensors (the principle of paper IV-B-2, "the link
closer to the body than the link with the robot's 6-axis sensor"): 80 N down on the left forearm
raises its press to 16.9 N and the stroke succeeds; 40 N up on the right lowers its press to
3.7 N (``scripts/kanna_press_map.py``). ``teacher_bodies`` keeps the upper arms available.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import lru_cache
from typing import Any, ClassVar, NamedTuple

import mujoco
import numpy as np

from latr.envs.tools import base
from latr.envs.tools.base import FEATURES, HISTORY, N_FEATURES, TeacherForce, TeachingRun
from latr.robot import motion
from latr.robot.control import ControllerConfig
from latr.robot.processes.planer import (
    PlanerConfig,
    PlanerProcess,
    PlanerRegime,
    PlanerSummary,
)
from latr.robot.sim import SimConfig, ToolSim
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
        base.check_motion(self, KannaError)


@lru_cache(maxsize=8)
def stroke_plan(
    stroke: KannaMotion,
    scene: str = "planer",
    board_top: float | None = None,
    shift: tuple[float, float] = (0.0, 0.0),
) -> MotionPlan:
    """The motion of one pull, generated once per ``(stroke, scene, board_top, shift)``.

    Args:
        stroke: the stroke.
        scene: a scene with a kanna (``planer``).
        board_top: world height of the board's edge [m] (the sole's height); None: the
            default :class:`PlanerConfig`'s.
        shift: the stroke moved by this much in world x and y [m] (a board placed elsewhere).

    Raises:
        latr.robot.motion.MotionError: the stroke is beyond the robot.
    """
    model, start = base.stand_tool_pose(scene)
    rot = np.empty(9)
    mujoco.mju_quat2Mat(rot, start[3:])
    yaw = math.atan2(rot[3], rot[0])
    start[3:] = (math.cos(0.5 * yaw), 0.0, 0.0, math.sin(0.5 * yaw))  # the sole level
    start[2] = PlanerConfig().board_top if board_top is None else board_top
    start[:2] += shift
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
    return base.frozen_plan(model, poses, f_def, stroke)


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


@dataclass(frozen=True)
class KannaConfig(base.FrameConfig):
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
    teacher_bodies: tuple[str, str] = ("rarm_link3", "larm_link3")
    """Bodies a teacher pushes on (right, left): the forearms (paper IV-C-1 and Fig. 10 name the
    upper arm; a push there barely reaches the wrists of this robot, see the module docstring);
    ``("rarm_link2", "larm_link2")`` for the upper arms."""
    teach_controller: ControllerConfig | None = field(default_factory=base.teaching_controller)
    """Controller while teaching; None: the learning one. Default: as the hacksaw's, a stiff
    press impedance (3 kN/m), so that the teacher's push reaches the board."""
    force_bound: float = 200.0
    """Bound of the force features in the observation space [N] (values are clipped)."""
    velocity_bound: float = 2.0
    """Bound of the velocity feature in the observation space [m/s] (values are clipped)."""
    observe_plan: bool = False
    """Append to the state what the robot commands itself: each hand's target offset on
    ``F_def`` [N] (right, left) and the stroke's phase (frame / ``n_frames``), 23 values in all.
    Not the paper's state (reaction forces and tool speed only, the default); a diagnostic of
    whether the learner needs a Markov state. While teaching the controller tracks ``F_def``, so
    the offsets read each hand's measured press less ``F_def``'s: the offset the learner would
    have commanded for the press the person made."""
    stroke_end_terminal: bool = True
    """End the episode at the pull's last frame as ``terminated`` (True) or ``truncated``.

    The paper leaves it open. A pull is one whole task here: the expert's verdict is its only
    reward, the board is unplaned again at the next reset, and nothing this pull does earns
    anything later, so the return of its last frame is the verdict alone. Truncation makes the
    learner bootstrap from the state after the last frame as if the work went on (the sweep in
    ``docs/results/kanna/before_terminal`` was made so). Either way, the DQN's values diverge on
    this task (``docs/results/kanna/README.md``)."""

    def __post_init__(self) -> None:
        base.check_config(self, KannaError)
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


class KannaEnv(base.ToolEnv[KannaConfig]):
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
    2. Frame ``n_frames`` (60), the pull's end: a termination (``stroke_end_terminal``, the
       default: the verdict is all the pull returns), or a truncation where that is False.
       The environment counts its own frames (no ``TimeLimit``).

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

    error: ClassVar[type[ValueError]] = KannaError
    COST_PARTS: ClassVar[tuple[str, ...]] = ("planer",)
    """``planer``: the process model's tick callback (see :meth:`frame_costs`)."""

    def __init__(self, config: KannaConfig | None = None, render_mode: str | None = None) -> None:
        self._check_render_mode(render_mode)
        self.config = c = config if config is not None else KannaConfig()
        self.plan = stroke_plan(c.stroke, c.sim.scene, c.planer.board_top)
        self.sim = ToolSim(c.sim, plan=self.plan)
        self.kanna = PlanerProcess(c.planer)
        self.kanna.bind(self.sim.model)
        self._setup(self.kanna.tick)
        self._volume0 = 0.0

    # ---------------------------------------------------------------- episode
    def _start(self, teaching: bool) -> tuple[np.ndarray, dict[str, Any]]:
        self.kanna.reset(keep_board=self.config.keep_board)  # before ToolSim.reset
        obs = self._restart_sim(teaching)
        self.kanna.trace_start()
        self._volume0 = self.kanna.removed_volume
        return self._begin(obs), {"frame": 0, "removed_volume": self._volume0}

    def _frame(
        self, delta: np.ndarray | None = None, target: np.ndarray | None = None
    ) -> base.Step:
        """Run one frame; with neither ``delta`` nor ``target`` the controller tracks ``F_def``."""
        c = self.config
        target, clamped = self._apply_target(delta, target)
        n0 = self.kanna.ticks
        obs = self._step_sim()
        trace = self.kanna.trace()
        regimes, chips = trace.regime[n0:], trace.chip[n0:]
        speeds = np.abs(trace.velocity[n0:])
        shares = np.bincount(regimes, minlength=len(REGIMES))[: len(REGIMES)] / max(len(regimes), 1)
        cutting = chips > 0
        fell = bool(obs.fallen)
        terminated, truncated = self._advance(obs)
        info = self._info(
            target,
            clamped,
            fell,
            chip=float(chips[cutting].mean()) if cutting.any() else 0.0,
            speed=float(speeds.mean()) if speeds.size else 0.0,
            regimes=dict(zip(REGIMES, shares.tolist(), strict=True)),
            reward_verdict=0.0,
        )
        reward = 0.0
        if terminated or truncated:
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

    # ---------------------------------------------------------------- teaching
    def run_teaching(self, teacher_force: TeacherForce, seed: int | None = None) -> TeachingRun:
        """Play one stroke on ``F_def`` while a teacher pushes on the arms (paper IV-C-1).

        The controller tracks the plan's ``F_def`` (:meth:`ToolSim.use_default_forces`, paper
        II-C) with the gains of ``teach_controller``; the teacher's force acts on
        ``teacher_bodies`` (the forearms by default, see the module docstring; Fig. 10: "the
        human holding the upper arm of the robot and correcting the force") through
        ``xfrc_applied`` at their centres of mass,
        every tick. The wrist sensors measure the resultant on the tool, which the states
        show. The episode is a normal one (reward at its end, ``info``); afterwards the
        environment needs a reset.

        Args:
            teacher_force: ``f(frame, state) -> [2, 3]`` world force on the (right, left) upper
                arm [N].
            seed: as for :meth:`reset`.

        Returns:
            :class:`~latr.envs.tools.base.TeachingRun`.

        Raises:
            KannaError: a teacher force that is not finite ``[2, 3]``.
        """
        return self._run_teaching(teacher_force, seed)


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
