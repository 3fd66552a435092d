"""The hacksaw task of paper IV-B on the simulated humanoid: one reciprocation per episode.

One episode is "a movement in which the hacksaw was reciprocated once, and an episode was
divided into 80 frames" (IV-B-1): the offline motion (:func:`latr.robot.motion.sawing_stroke` +
:func:`latr.robot.motion.generate_motion`, a 10 cm push and pull in 1.6 s) is played by the
real-time controller (:class:`latr.robot.sim.ToolSim`, 20 ms frames of ten 2 ms ticks) while the
learner changes the target reaction force of each hand every frame. The cutting process
(:class:`latr.robot.processes.saw.SawProcess`) runs as a tick callback: its forces reach the
wrist sensors, it deepens the kerf, and its per-tick contact trace drives a sound synthesiser
(:class:`latr.sound.synth.Synthesizer`, one randomised per episode, as one recording) frame by
frame, so that each frame's 20 ms of audio exist when the frame ends. Each frame is judged from
the spectrogram of a causal window of that audio (the learner cannot hear the future), and the
reward counts the frames judged expert-like (IV-B-1: "for 80 frames that constitute one episode,
the sound in each frame is identified, and the total number of frames determined to be close
to the expert operation is calculated as a reward").

Choices the paper leaves open (all in :class:`HacksawConfig`):

- **Which force the actions change** (Fig. 4: "target contact force"): the *press* component
  (tool z) by default (``force_component``); the other component follows the plan's ``F_def``.
  The action changes an offset added to ``F_def``: the press part of ``F_def`` is constant over
  the stroke, so the press target starts at ``F_def`` (4 N per hand, a deliberately light
  heuristic: paper II-A, ``F_def`` "is an approximate value, which is not appropriate for
  actually using a tool") and moves by the action's steps. The target is clamped to
  ``target_limits`` (0 to 40 N per hand; the controller's own norm limit is 60 N).
- **The wood**: uncut at every episode by default (``keep_kerf=False``: every episode the same
  task, seeded episodes reproducible); with ``keep_kerf`` the kerf deepens from episode to
  episode (the slowly changing environment LATR's demonstration decay is made for) and a fresh
  cut starts once it is ``fresh_cut_depth`` deep.
- **Which audio a frame is judged by**: the ``L + 2 C`` samples (``L`` = 320 samples = 20 ms,
  ``C = window_context`` = 40 ms; 97 ms, a ``64 x 14`` log-mel image) that *end* at the frame's
  end, :func:`latr.sound.spectrogram.frame_windows` with ``causal=True``. The microphone runs
  before the stroke: each episode's recording starts with a contact-free pre-roll (room noise
  only, 78 ms) so that the first frames' windows read audio, not padding.
- **The judge** (``reward``): ``"classifier"`` (default), the NIN classifier of
  :mod:`latr.sound.classifier` whose weights ship with the package (loaded on the first reset;
  any :class:`FrameJudge` can be passed instead), or ``"oracle"``, a
  ground-truth judge from the cutting model (:class:`OracleConfig`: the blade moves, is neither
  stuck nor binding, and its chip per tooth lies in a band). The oracle's verdict is in ``info``
  whichever judge gives the reward. A frame in which the robot falls is never expert-like.
- **Success** (``info["is_success"]``): at least ``success_fraction`` (half) of the frames judged
  expert-like and no fall.

Teaching (paper IV-B-2): :meth:`HacksawEnv.run_teaching` plays an episode with the controller on
``F_def`` (:meth:`ToolSim.use_default_forces`) while a teacher pushes on each forearm (a link
closer to the body than the wrist sensor, so the sensor measures the resultant), and returns the
states, rewards, episode ends and the teacher's forces.

The motion is generated once per :class:`HacksawMotion` and scene and kept for the process
(:func:`stroke_plan`); an environment costs a model load and a controller set-up.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from functools import lru_cache
from typing import Any, ClassVar, NamedTuple, Protocol, runtime_checkable

import numpy as np

from latr.envs.tools import base
from latr.envs.tools.base import FEATURES, HISTORY, N_FEATURES, TeacherForce, TeachingRun
from latr.robot import motion
from latr.robot.control import ControllerConfig
from latr.robot.processes.saw import SawConfig, SawProcess, SawRegime, SawTrace
from latr.robot.sim import SimConfig, ToolSim
from latr.robot.types import MotionPlan
from latr.sound.audio import SAMPLE_RATE, SoundError
from latr.sound.spectrogram import SpectrogramConfig, frame_layout, frame_windows
from latr.sound.synth import ContactTrace, SynthConfig, Synthesizer, SynthRanges

REGIMES = tuple(r.name.lower() for r in SawRegime)
"""Names of the cutting regimes (:class:`~latr.robot.processes.saw.SawRegime`), by value."""

REWARDS = ("oracle", "classifier")
"""Valid values of :attr:`HacksawConfig.reward`."""

COMPONENTS = ("press", "push")
"""Valid values of :attr:`HacksawConfig.force_component` (tool z, tool x)."""


class HacksawError(ValueError):
    """A bad hacksaw configuration, a missing judge, or a misuse of the environment."""


@runtime_checkable
class FrameJudge(Protocol):
    """Judges spectrogram windows: is each frame's sound close to the expert's (paper IV-B-1)?

    ``latr.sound.classifier.SawJudge`` is one. A judge may also carry ``frames`` (with
    ``frame_dt``, ``context`` and ``spectrogram``): the environment then checks that it makes
    its windows the same way.
    """

    def judge(self, windows: np.ndarray) -> np.ndarray:
        """Expert-like or not, ``bool [N]``, for dB windows ``float32 [N, F, T]``."""
        ...


@dataclass(frozen=True)
class HacksawMotion:
    """The offline motion of one reciprocation (paper II-A, IV-B-1): stroke and ``F_def``.

    :func:`latr.robot.motion.sawing_stroke` from the tool pose of the scene's ``stand`` keyframe,
    closed into a full period (its first sample repeated at the end, so that the stroke ends
    where it starts), then :func:`latr.robot.motion.generate_motion`.
    """

    stroke_length: float = 0.10
    """Push length L [m] (as ``latr robot plot``); the controller's admittance along the blade
    shortens the realised stroke as the cutting resistance grows (about 7.5 cm at 12 N press
    per hand)."""
    duration: float = 1.6
    """One push and one pull [s]: 80 frames of 20 ms (paper IV-B-1)."""
    n_samples: int = 40
    """Samples of the stroke (the plan has one more, the closing sample), 40 ms apart."""
    press_force: float = 8.0
    """Total heuristic press reaction of ``F_def`` [N] (4 N per hand). Deliberately light:
    paper II-A calls ``F_def`` approximate and "not appropriate for actually using a tool"; at
    4 N per hand the teeth skate for much of the stroke (the sweep in
    :mod:`latr.envs.tools.hacksaw_data`), so there is something to learn and to teach."""
    drive_force: float = 12.0
    """Peak total cutting resistance of ``F_def`` along the blade [N] (as ``latr robot plot``);
    also the push/pull target while the actions change the press."""
    motion: motion.MotionConfig = field(default_factory=motion.MotionConfig)
    """Settings of the full-body IK and torque distribution."""

    def __post_init__(self) -> None:
        base.check_motion(self, HacksawError)


@lru_cache(maxsize=8)
def stroke_plan(
    stroke: HacksawMotion,
    scene: str = "workbench",
    offset: tuple[float, float, float] = (0.0, 0.0, 0.0),
) -> MotionPlan:
    """The motion of one reciprocation, generated once per ``(stroke, scene, offset)``.

    Generation (full-body IK and torque distribution of 41 samples) takes 1-2 s; every
    environment with the same motion shares the result. The plan's arrays are read-only.

    Args:
        stroke: the stroke.
        scene: a scene with a hacksaw (``workbench``).
        offset: the tool poses moved by this much in world x, y, z [m]: a bar placed elsewhere,
            or (negative z) the motion of a kerf that deep (the admittance follows a few
            millimetres; a deep cut needs the offline motion again).

    Raises:
        latr.robot.motion.MotionError: the stroke is beyond the robot.
    """
    model, start = base.stand_tool_pose(scene)
    start[:3] += offset
    poses, f_def = motion.sawing_stroke(
        start,
        n_samples=stroke.n_samples,
        stroke_length=stroke.stroke_length,
        press_force=stroke.press_force,
        drive_force=stroke.drive_force,
    )
    poses = np.concatenate([poses, poses[:1]])  # close the period: back at the start
    f_def = np.concatenate([f_def, f_def[:1]])
    return base.frozen_plan(model, poses, f_def, stroke)


@dataclass(frozen=True)
class OracleConfig:
    """The ground-truth judge: a frame cut well (from the cutting model, not from the sound).

    A frame is good when, over its ticks, the blade (1) moves, mean ``|v| >= min_speed``;
    (2) does not stick, stuck fraction ``<= max_stuck``; (3) does not bind, binding fraction
    ``<= max_binding``; and (4) its mean chip per tooth over the sliding ticks (skating ticks
    count as 0) lies in ``chip_band``, scaled on the pull by the saw's ``pull_efficiency`` (the
    teeth's backs give that fraction of the push's chip at the same load, so the scaled band is
    the same tooth load). The frames at the stroke's reversals (the blade at rest) are never
    good; the best strokes score about 56 of 80.
    """

    min_speed: float = 0.02
    """Least mean blade speed of a good frame [m/s] (a fifth of the stroke's mean speed)."""
    max_stuck: float = 0.25
    """Largest share of the frame's ticks in the stick phase [-] (stick-slip chatter above)."""
    max_binding: float = 0.1
    """Largest share of the frame's ticks binding (packed sawdust, twisted blade) [-]."""
    chip_band: tuple[float, float] = (5e-6, 20e-6)
    """Mean uncut chip per tooth of a good push frame [m]. Lower end: a fifth of the teeth's
    edge radius (25 um); thinner chips are mostly ploughing and rubbing (the minimum chip
    thickness of micro-cutting is 0.2-0.4 edge radii). Upper end: three quarters of the gullet
    capacity (26 um for the 45 mm cut): a quarter of the load then packs sawdust against the
    kerf walls, the binding ratio of the cutting model."""
    scale_pull: bool = True
    """Scale ``chip_band`` by the saw's ``pull_efficiency`` on the pull (False: the same band on
    both strokes, which no pull reaches)."""

    def __post_init__(self) -> None:
        lo, hi = self.chip_band
        if not (0 <= lo < hi):
            raise HacksawError(
                "OracleConfig.chip_band must be (low, high), 0 <= low < high [m], "
                f"got {self.chip_band!r}"
            )
        for name in ("min_speed", "max_stuck", "max_binding"):
            if not getattr(self, name) >= 0:
                raise HacksawError(f"OracleConfig.{name} must be >= 0, got {getattr(self, name)!r}")


class FrameVerdict(NamedTuple):
    """The oracle's reading of one frame (:func:`oracle_verdict`).

    Attributes:
        good: the frame cut well (every criterion of :class:`OracleConfig`).
        speed: mean ``|v|`` of the blade [m/s].
        direction: +1 push (mean velocity >= 0), -1 pull.
        chip: mean chip per tooth over the sliding ticks [m] (0 if always stuck).
        regimes: share of the frame's ticks in each regime, ``[5]`` in :data:`REGIMES` order.
    """

    good: bool
    speed: float
    direction: int
    chip: float
    regimes: np.ndarray


def oracle_verdict(
    trace: SawTrace, regimes: np.ndarray, oracle: OracleConfig, saw: SawConfig
) -> FrameVerdict:
    """Judge one frame from the cutting model's ticks (see :class:`OracleConfig`).

    Args:
        trace: the frame's per-tick trace ``[T]``.
        regimes: the frame's per-tick regimes ``[T]`` (:class:`SawRegime` values).
        oracle: the criteria.
        saw: the saw (its ``pull_efficiency`` scales the band on the pull).
    """
    n = len(trace.velocity)
    if n == 0:
        return FrameVerdict(False, 0.0, 1, 0.0, np.zeros(len(REGIMES)))
    shares = np.bincount(regimes, minlength=len(REGIMES))[: len(REGIMES)] / n
    speed = float(np.mean(np.abs(trace.velocity)))
    direction = 1 if float(np.mean(trace.velocity)) >= 0 else -1
    sliding = ~trace.stuck
    chip = float(np.mean(trace.chip[sliding])) if sliding.any() else 0.0
    scale = saw.pull_efficiency if (direction < 0 and oracle.scale_pull) else 1.0
    lo, hi = oracle.chip_band
    good = (
        speed >= oracle.min_speed
        and shares[SawRegime.STUCK] <= oracle.max_stuck
        and shares[SawRegime.BINDING] <= oracle.max_binding
        and scale * lo <= chip <= scale * hi
    )
    return FrameVerdict(bool(good), speed, direction, chip, shares)


@dataclass(frozen=True)
class HacksawConfig(base.FrameConfig):
    """Everything the hacksaw environment needs; the choices the paper leaves open are here."""

    n_frames: int = 80
    """Learning frames per episode (paper IV-B-1: 80, one reciprocation)."""
    stroke: HacksawMotion = field(default_factory=HacksawMotion)
    """The offline motion (push and pull, ``F_def``)."""
    sim: SimConfig = field(default_factory=SimConfig)
    """Frame simulator: 2 ms ticks, 20 ms frames, controller gains, fall thresholds."""
    saw: SawConfig = field(default_factory=SawConfig)
    """The cutting process (blade, wood, friction)."""
    force_component: str = "press"
    """Component of each hand's target reaction force the actions change, ``press`` (tool z)
    or ``push`` (tool x); the other follows ``F_def``."""
    action_steps: tuple[float, ...] = (1.0, 0.5, 0.0, -0.5, -1.0)
    """Changes of a hand's target per frame [N] (paper IV-B-1: strengthen, strengthen slightly,
    keep, weaken slightly, weaken: ±1 N and ±0.5 N); the actions are their pairs."""
    target_limits: tuple[float, float] = (0.0, 40.0)
    """Clamp of each hand's target (the changed component) [N]: no pull on the wood, and two
    thirds of the controller's 60 N limit per hand. With ``force_component="push"`` give
    negative limits too (the cutting resistance of a push is a negative reaction)."""
    keep_kerf: bool = False
    """Keep the kerf from episode to episode (False: uncut wood at every reset)."""
    fresh_cut_depth: float = 0.030
    """With ``keep_kerf``: a reset starts a fresh cut once the kerf is this deep [m] (two thirds
    of the 45 mm bar)."""
    reward: str = "classifier"
    """Who judges the frames: ``classifier`` (the NIN sound classifier of
    :mod:`latr.sound.classifier`, paper IV-B-1; the package's weights or ``classifier_path``) or
    ``oracle`` (the cutting model's own verdict, a perfect judge that needs no weights)."""
    classifier_path: str | None = None
    """Weights of the classifier (``.pt``, ``.json`` or their folder); None: the package's."""
    oracle: OracleConfig = field(default_factory=OracleConfig)
    """The ground-truth judge's criteria."""
    window_context: float = 0.04
    """Context ``C`` of a frame's window [s]: the frame reads ``L + 2 C`` of audio ending at its
    end (97 ms with the default spectrogram)."""
    spectrogram: SpectrogramConfig = field(default_factory=SpectrogramConfig)
    """The spectrogram of the windows (log-mel, 64 bands, 5 ms hop)."""
    randomize_sound: bool = True
    """Draw each episode's synthesiser with :meth:`SynthConfig.sample` (recording to
    recording); False: the nominal ``SynthConfig()``."""
    sound_ranges: SynthRanges | None = None
    """Where the synthesisers are drawn from (None: :class:`SynthRanges` defaults)."""
    success_fraction: float = 0.5
    """``is_success``: at least this share of the frames judged expert-like, and no fall."""
    fall_penalty: float = 0.0
    """Reward added on the frame the robot falls (as ``-fall_penalty``); 0: the paper's reward,
    the lost frames are the penalty."""
    teacher_bodies: tuple[str, str] = ("rarm_link3", "larm_link3")
    """Bodies a teacher pushes on (right, left): the forearms (elbow to wrist), closer to the
    body than the wrist sensors (paper IV-B-2)."""
    teach_controller: ControllerConfig | None = field(default_factory=base.teaching_controller)
    """Controller while teaching; None: the learning one. Default: the learning gains with a
    stiff press impedance (3 kN/m, about the arm's own contact stiffness, instead of 30 N/m).
    With the soft learning admittance the controller realises ``F_def`` against the teacher
    within ~0.1 s (measured: 30 N down on each forearm raise the wrist press by 0.3 N); with the
    stiff one the hands stay near the plan and a teacher's push reaches the wood (20 N raise it
    by about 3.3 N per hand). The price: without a teacher the stiff hands press about 7.5 N
    (the plan's posture against the bar) instead of ``F_def``'s 4 N."""
    force_bound: float = 200.0
    """Bound of the force features in the observation space [N] (values are clipped)."""
    velocity_bound: float = 2.0
    """Bound of the velocity feature in the observation space [m/s] (values are clipped)."""
    observe_plan: bool = False
    """Also observe the hands' target offsets on ``F_def`` and the phase (a diagnostic, not the
    paper's state; as :attr:`latr.envs.tools.kanna.KannaConfig.observe_plan`)."""
    stroke_end_terminal: bool = False
    """End the episode at the stroke's last frame as ``terminated`` (True) or ``truncated``
    (False, the default: sawing goes on stroke after stroke until the cut is through, so the
    learner bootstraps from the state after the stroke; with the frame rewards and gamma 0.95
    this reaches about 20 frames ahead). The kanna's pulls are separate tasks and end
    ``terminated`` (``KannaConfig.stroke_end_terminal``)."""

    def __post_init__(self) -> None:
        base.check_config(self, HacksawError)
        if self.force_component not in COMPONENTS:
            raise HacksawError(
                f"unknown force_component {self.force_component!r}; valid: {COMPONENTS}"
            )
        if self.reward not in REWARDS:
            raise HacksawError(f"unknown reward {self.reward!r}; valid: {REWARDS}")
        if not 0.0 <= self.success_fraction <= 1.0:
            raise HacksawError(
                f"success_fraction must lie in [0, 1], got {self.success_fraction!r}"
            )
        if not (self.fresh_cut_depth > 0 and self.window_context >= 0 and self.fall_penalty >= 0):
            raise HacksawError("fresh_cut_depth must be > 0, window_context and fall_penalty >= 0")
        if self.sim.scene != "workbench":
            raise HacksawError(f"the hacksaw needs the 'workbench' scene, got {self.sim.scene!r}")
        frame_layout(self.frame_dt, self.window_context, self.spectrogram, causal=True)


def load_judge(path: str | None = None) -> FrameJudge:
    """The shipped NIN saw classifier as a :class:`FrameJudge`.

    Raises:
        HacksawError: the classifier module or its weights are missing or unusable; the message
            says how to get them (or to use ``reward="oracle"``).
    """
    try:
        from latr.sound import classifier
    except ImportError as err:
        raise HacksawError(
            "reward='classifier' needs the NIN saw classifier, latr.sound.classifier, which "
            f"cannot be imported ({err}); install a latr version that has it, or use "
            "HacksawConfig(reward='oracle')"
        ) from err
    try:
        judge = classifier.load_classifier(path)
    except SoundError as err:
        raise HacksawError(
            f"reward='classifier': {err}; or use HacksawConfig(reward='oracle')"
        ) from err
    except AttributeError as err:  # a classifier module without the loader
        raise HacksawError(
            f"latr.sound.classifier has no load_classifier ({err}); use "
            "HacksawConfig(reward='oracle')"
        ) from err
    return judge


class HacksawEnv(base.ToolEnv[HacksawConfig]):
    """A humanoid saws a wooden bar, one push and pull per episode (paper IV-B).

    ## Description
    The robot stands at a bench holding a hacksaw with both hands, the blade on a 45 mm pine bar.
    Its offline motion pushes the saw 10 cm along the blade and pulls it back in 1.6 s (80
    frames of 20 ms); the real-time controller realises a target reaction force per hand by
    impedance control and keeps the robot balanced. The learner sets the target press of each
    hand. Pressing too lightly makes the teeth skate, too hard clogs the gullets and makes the
    blade bind and stick (and a stuck saw can push the robot over); in between the saw cuts.

    ## Action Space
    ``Discrete(25)``: ``a = 5 i_right + i_left``; hand ``h``'s target changes by
    ``action_steps[i_h]`` before the frame:

    | ``i`` | change  | paper (IV-B-1)          |
    |-------|---------|-------------------------|
    | 0     | +1 N    | strengthen              |
    | 1     | +0.5 N  | strengthen slightly     |
    | 2     | 0       | not changing            |
    | 3     | -0.5 N  | weaken slightly         |
    | 4     | -1 N    | weaken                  |

    Action 12 keeps both targets. The changed component is the press (tool z, the reaction the
    wood pushes back with; ``force_component="push"``: tool x). Its target starts at ``F_def``
    (4 N per hand) and is clamped to ``target_limits`` (0 to 40 N).

    ## Observation Space
    ``Box(20,)``, ``float32``: the 5 features of the last 4 frames, oldest first (index
    ``5 k + j``, ``k = 0`` three frames ago, ``k = 3`` the frame just simulated). Features of a
    frame (paper IV-B-1), read at its end:

    | ``j`` | feature                                                       | unit | bound |
    |-------|---------------------------------------------------------------|------|-------|
    | 0     | right hand reaction along the blade (push/pull, tool x)       | N    | ±200  |
    | 1     | right hand press reaction (tool z)                            | N    | ±200  |
    | 2     | left hand reaction along the blade                            | N    | ±200  |
    | 3     | left hand press reaction                                      | N    | ±200  |
    | 4     | tool velocity along the blade (+ = push)                      | m/s  | ±2    |

    The forces are the load-compensated, filtered wrist F/T readings (reaction of the tool on
    the hand: a press gives +z, the cutting resistance of a push gives -x); values beyond the
    bounds are clipped.

    ## Rewards
    ``r_t = 1`` if frame ``t``'s sound is judged expert-like, else 0 (paper IV-B-1), so an
    episode's total is 0-80. The frame's image: the log-mel spectrogram of the 97 ms of audio
    ending at the frame's end. The judge: the NIN classifier (``reward="classifier"``, default)
    or the cutting model's oracle (``"oracle"``). On a fall frame, ``-fall_penalty`` (0).
    ``info`` carries the terms ``reward_judged`` and ``reward_fall``; they sum to the reward.

    ## Starting State
    The plan's first posture, settled for 0.3 s under the controller tracking ``F_def``; the
    press targets at ``F_def``; the wood uncut (``keep_kerf``: the last kerf); a synthesiser
    drawn from ``self.np_random`` (a new recording). The first state repeats the features at
    rest four times.

    ## Episode End
    1. Termination: the robot falls (waist tilt, low waist, centre of pressure at the edge of
       the support polygon, unstable simulation); the frame of the fall scores 0.
    2. Truncation: frame ``n_frames`` (80), the end of the reciprocation. The environment counts
       its own frames (no ``TimeLimit``); ``max_episode_steps`` says where.

    ## Info
    Every frame: ``frame``, ``target`` (the changed component per hand [N]), ``clamped``,
    ``judged``, ``oracle`` (the oracle's verdict), ``reward_judged``, ``reward_fall``, ``chip``
    [m], ``speed`` [m/s], ``regimes`` (share of the frame's ticks per regime), ``depth`` (kerf
    [m]), ``depth_gain`` (this episode [m]), ``fell``, ``fall_reason``. At the episode's end
    also ``stroke`` (``judged`` and ``oracle`` per frame ``bool [T]``, ``reward``,
    ``oracle_reward``, ``depth_gain``, ``depth``, ``regimes`` over the episode's ticks,
    ``mean_chip``, ``frames``, ``fell``) and ``is_success``.

    ## Arguments
    | Parameter  | Type          | Default             | Description                         |
    |------------|---------------|---------------------|-------------------------------------|
    | ``config`` | HacksawConfig | ``HacksawConfig()`` | every setting                       |
    | ``judge``  | FrameJudge    | None                | used with ``reward="classifier"``   |
    |            |               |                     | instead of loading the classifier   |
    """

    error: ClassVar[type[ValueError]] = HacksawError
    COST_PARTS: ClassVar[tuple[str, ...]] = ("cutting", "synthesis", "window", "judge")
    """``cutting`` (the saw's tick callback), ``synthesis`` (the frame's audio), ``window``
    (its spectrogram image), ``judge`` (classifier or oracle): see :meth:`frame_costs`."""

    def __init__(
        self,
        config: HacksawConfig | None = None,
        judge: FrameJudge | None = None,
        render_mode: str | None = None,
    ) -> None:
        self._check_render_mode(render_mode)
        if judge is not None and not isinstance(judge, FrameJudge):
            raise HacksawError(
                f"judge must have judge(windows) -> bool [N], got {type(judge).__name__}"
            )
        self.config = c = config if config is not None else HacksawConfig()
        self.plan = stroke_plan(c.stroke, c.sim.scene)
        self.sim = ToolSim(c.sim, plan=self.plan)
        self.saw = SawProcess(c.saw)
        self.saw.bind(self.sim.model)
        self._setup(self.saw.tick)

        self._judge = judge
        if judge is not None:
            self._check_judge_frames(judge)
        self._component = 1 if c.force_component == "press" else 0
        self._layout = frame_layout(c.frame_dt, c.window_context, c.spectrogram, causal=True)
        ticks = self.sim.config.frame_ticks
        self._tick_samples = c.sim.timestep * SAMPLE_RATE
        self._pre_ticks = math.ceil((self._layout.span - self._layout.frame) / self._tick_samples)
        if round(ticks * self._tick_samples) != self._layout.frame:
            raise HacksawError(
                f"a frame of {ticks} ticks of {c.sim.timestep} s is not {self._layout.frame} "
                f"audio samples at {SAMPLE_RATE} Hz"
            )

        self._synth: Synthesizer | None = None
        self._audio: list[np.ndarray] = []
        self._pre_roll = 0
        self._depth0 = 0.0
        self._judged: list[bool] = []
        self._oracle: list[bool] = []
        self._ep_regimes = np.zeros(len(REGIMES))
        self._ep_chip = [0.0, 0]
        self._fresh_cut = False

    # ---------------------------------------------------------------- properties
    @property
    def judge(self) -> FrameJudge | None:
        """The sound judge (None until the first reset with ``reward="classifier"``)."""
        return self._judge

    def recording(self) -> tuple[np.ndarray, int]:
        """This episode's audio so far and the sample where frame 0 starts (the pre-roll's length).

        Returns:
            ``(float32 [pre + t L], pre)``: frame ``i`` is ``audio[pre + i L : pre + (i + 1) L]``.
        """
        audio = np.concatenate(self._audio) if self._audio else np.zeros(0, np.float32)
        return audio, self._pre_roll

    # ---------------------------------------------------------------- episode
    def _start(self, teaching: bool) -> tuple[np.ndarray, dict[str, Any]]:
        c = self.config
        if c.reward == "classifier" and self._judge is None:
            self._judge = load_judge(c.classifier_path)
            self._check_judge_frames(self._judge)
        rng = self.np_random
        self._fresh_cut = c.keep_kerf and self.saw.depth >= c.fresh_cut_depth
        self.saw.reset(keep_kerf=c.keep_kerf and not self._fresh_cut)  # before ToolSim.reset
        obs = self._restart_sim(teaching)
        self.saw.trace_start()
        synth = SynthConfig.sample(rng, c.sound_ranges) if c.randomize_sound else SynthConfig()
        self._synth = Synthesizer(synth, rng)
        pre = self._synth.process(self._silence(self._pre_ticks))  # the microphone runs already
        self._audio = [pre]
        self._pre_roll = pre.size
        self._depth0 = self.saw.depth
        self._judged, self._oracle = [], []
        self._ep_regimes = np.zeros(len(REGIMES))
        self._ep_chip = [0.0, 0]
        info = {"frame": 0, "depth": self.saw.depth, "fresh_cut": bool(self._fresh_cut)}
        return self._begin(obs), info

    def _check_judge_frames(self, judge: FrameJudge) -> None:
        frames = getattr(judge, "frames", None)
        if frames is None:
            return
        c = self.config
        mine = (c.frame_dt, c.window_context, c.spectrogram)
        theirs = tuple(getattr(frames, k, None) for k in ("frame_dt", "context", "spectrogram"))
        if not (
            theirs[0] is not None
            and math.isclose(float(theirs[0]), mine[0])
            and theirs[1] is not None
            and math.isclose(float(theirs[1]), mine[1])
            and theirs[2] == mine[2]
            and getattr(frames, "causal", True)  # the env hears only the past
        ):
            raise HacksawError(
                f"the classifier's windows (frame_dt={theirs[0]}, context={theirs[1]}, "
                f"causal={getattr(frames, 'causal', True)}, {theirs[2]}) are not the "
                f"environment's (causal windows, frame_dt={mine[0]}, "
                f"window_context={mine[1]}, {mine[2]}); set HacksawConfig(window_context=..., "
                "spectrogram=...) to match the classifier"
            )

    def _silence(self, n_ticks: int) -> ContactTrace:
        z = np.zeros(n_ticks)
        return ContactTrace(
            self.config.sim.timestep,
            z,
            z,
            z,
            z,
            z,
            np.zeros(n_ticks, bool),
            self.config.saw.tooth_pitch,
        )

    # ---------------------------------------------------------------- stepping
    def _frame(
        self, delta: np.ndarray | None = None, target: np.ndarray | None = None
    ) -> base.Step:
        """Run one frame and judge it.

        The changed component's target moves by ``delta`` or is set to ``target`` per hand [N];
        with neither, the controller tracks ``F_def`` (teaching). ``F_def`` is read at the
        frame's middle.
        """
        c, sim = self.config, self.sim
        target, clamped = self._apply_target(delta, target)
        self.saw.trace_start()
        obs = self._step_sim()
        t1 = time.perf_counter()
        trace, regimes = self.saw.trace(), self.saw.regimes()
        assert self._synth is not None
        audio = self._synth.process(trace)
        missing = sim.config.frame_ticks - len(trace.velocity)
        if missing > 0:  # the robot fell: the rest of the frame is contact-free
            audio = np.concatenate([audio, self._synth.process(self._silence(missing))])
        self._audio.append(audio)
        t2 = time.perf_counter()
        image = self._window()
        t3 = time.perf_counter()
        verdict = oracle_verdict(trace, regimes, c.oracle, c.saw)
        if c.reward == "oracle":
            judged = verdict.good
        else:
            assert self._judge is not None
            out = np.asarray(self._judge.judge(image[None]))
            if out.shape != (1,):
                raise HacksawError(f"the judge returned shape {out.shape} for one window, not (1,)")
            judged = bool(out[0])
        t4 = time.perf_counter()
        fell = bool(obs.fallen)
        judged = judged and not fell
        self._cost["synthesis"] += t2 - t1
        self._cost["window"] += t3 - t2
        self._cost["judge"] += t4 - t3

        self._judged.append(judged)
        self._oracle.append(verdict.good and not fell)
        n = len(trace.velocity)
        self._ep_regimes += verdict.regimes * n
        sliding = ~trace.stuck
        self._ep_chip[0] += float(trace.chip[sliding].sum())
        self._ep_chip[1] += int(sliding.sum())
        terminated, truncated = self._advance(obs)

        reward_judged = 1.0 if judged else 0.0
        reward_fall = -c.fall_penalty if fell else 0.0
        info = self._info(
            target,
            clamped,
            fell,
            judged=judged,
            oracle=verdict.good and not fell,
            reward_judged=reward_judged,
            reward_fall=reward_fall,
            chip=verdict.chip,
            speed=verdict.speed,
            regimes=dict(zip(REGIMES, verdict.regimes.tolist(), strict=True)),
            depth=self.saw.depth,
            depth_gain=self.saw.depth - self._depth0,
        )
        if terminated or truncated:
            info["stroke"] = self._summary(fell)
            info["is_success"] = bool(
                not fell and sum(self._judged) >= c.success_fraction * c.n_frames
            )
        return self._state(), reward_judged + reward_fall, terminated, truncated, info

    def _window(self) -> np.ndarray:
        """The causal spectrogram image of the frame just recorded ``[F, W]``."""
        span = self._layout.span
        tail: list[np.ndarray] = []
        have = 0
        for piece in reversed(self._audio):
            tail.append(piece)
            have += piece.size
            if have >= span:
                break
        audio = np.concatenate(tail[::-1])
        c = self.config
        images = frame_windows(
            audio,
            SAMPLE_RATE,
            1,
            c.frame_dt,
            c.window_context,
            c.spectrogram,
            causal=True,
            start=audio.size - self._layout.frame,
        )
        return images[0]

    def _summary(self, fell: bool) -> dict[str, Any]:
        ticks = max(float(self._ep_regimes.sum()), 1.0)
        chip_sum, chip_n = self._ep_chip
        judged = np.array(self._judged, dtype=bool)
        oracle = np.array(self._oracle, dtype=bool)
        return {
            "judged": judged,
            "oracle": oracle,
            "reward": int(judged.sum()),
            "oracle_reward": int(oracle.sum()),
            "depth_gain": self.saw.depth - self._depth0,
            "depth": self.saw.depth,
            "regimes": dict(zip(REGIMES, (self._ep_regimes / ticks).tolist(), strict=True)),
            "mean_chip": chip_sum / chip_n if chip_n else 0.0,
            "frames": self._frame_index,
            "fell": fell,
        }

    # ---------------------------------------------------------------- teaching
    def run_teaching(self, teacher_force: TeacherForce, seed: int | None = None) -> TeachingRun:
        """Play one episode on ``F_def`` while a teacher pushes on the forearms (paper IV-B-2).

        The controller tracks the plan's ``F_def`` (:meth:`ToolSim.use_default_forces`, paper
        II-C: "in the case of teaching, the controller receives F_def") with the gains of
        ``teach_controller``; the teacher's force acts on ``teacher_bodies`` (the forearms,
        between the elbow and the wrist sensor) through ``xfrc_applied`` at their centres of
        mass, every tick of the frame. The wrist sensors measure the resultant of robot and
        teacher on the tool, which is what the states show. The episode is a normal one
        (rewards, ``info``, its end); afterwards the environment needs a reset.

        Args:
            teacher_force: ``f(frame, state) -> [2, 3]`` world force on (right, left) [N].
            seed: as for :meth:`reset`.

        Returns:
            :class:`TeachingRun`.

        Raises:
            HacksawError: a teacher force that is not finite ``[2, 3]``.
        """
        return self._run_teaching(teacher_force, seed)


__all__ = [
    "COMPONENTS",
    "FEATURES",
    "HISTORY",
    "N_FEATURES",
    "REGIMES",
    "REWARDS",
    "FrameJudge",
    "FrameVerdict",
    "HacksawConfig",
    "HacksawEnv",
    "HacksawError",
    "HacksawMotion",
    "OracleConfig",
    "TeacherForce",
    "TeachingRun",
    "load_judge",
    "oracle_verdict",
    "stroke_plan",
]
