"""Building the small bookshelf of paper IV-D with the learned skills (``latr bookshelf``).

"The bookshelf is made of (A) two square bars and (B) two flat plates": the humanoid planes the
edges of the plates with the kanna (:mod:`latr.envs.tools.kanna`), cuts the bars to 45 deg with
the hacksaw (:mod:`latr.envs.tools.hacksaw`), and hands over to a person, who glues the parts
together (paper: "A person assembles parts (A) and (B) with adhesive"). Each stroke is one
episode of the tool's environment played by a learned skill (a Q-network choosing the press
changes from the states alone, greedily); the work piece stays from stroke to stroke and the
offline motion is generated anew as it changes.

Choices (all in :class:`BookshelfConfig`):

- **Plates (B)**: the 320 x 45 x 12 mm board of the ``planer`` scene; its front edge "cut off"
  (paper Fig. 13 (B), Fig. 14 (a): "shaves and cuts off edge of wooden plate"): the sawn surface
  of the edge shaved off over ``PlateJob.stretch`` (80 mm, what one pull covers at full speed)
  by a finishing shaving, every 5 mm bin of the stretch planed ``PlateJob.depth`` ± ``tolerance``
  (35 ± 20 um) deep. Strokes go on until every bin is within the band, at most
  ``max_strokes``; a bin dug in deeper than the band puts the plate out of tolerance (wood
  cannot be put back): it is reported and retried on a new board, up to ``attempts``. A bin
  that a stroke skipped is not reliably shaved by the next (measured: with skills that skip on
  15-26 % of the pull, bins stayed unplaned over 8 strokes, ``scripts/kanna_skill_check.py``):
  the job needs a skill that does not skip, and the shipped kanna skill is one
  (``latr/data/skills/skills.json`` says how it was made and chosen).
  **Not a 0.5 mm chamfer**, measured: the kanna's 270 mm sole rides on the
  highest points under it, so a second pass over the same 80-95 mm of a longer edge does not cut
  (the blade's 40 um protrusion is used up against the unplaned rest), and the robot's pull
  does not cover a 320 mm edge at cutting speed (12 cm pulls at three positions along the
  board, and a 30 cm pull, both leave unplaned stretches that hold the sole up); a 45 deg bevel
  would change the shaving's width from stroke to stroke, which the skill was not trained on.
- **Bars (A)**: 30 x 30 mm square bars, turned by 45 deg on the bench for a mitre, so that the
  cut is ``30 mm / sin 45 deg`` = 42.4 mm long along the stroke (``SawConfig.fit_scene``), on a
  15 mm packing block so that their top is where the scene's bar's top is. A 45 mm bar is not
  used: the robot falls (centre of pressure at the support edge) once the hands are lowered by
  more than about 34 mm. The kerf deepens stroke by stroke (``keep_kerf``); every
  ``BarJob.replan_step`` (5 mm) of depth the offline motion is generated again with the tool
  poses lowered to the kerf's bottom (full-body IK and torque distribution, paper II-A). Strokes
  go on until the cut is through. The measured **cut angle** is the bar's placement (45 deg plus
  the person's clamping error, drawn per bar) plus the blade's mean heading deviation over the
  cut (the tool frame's yaw against the plan's, weighted by the depth each stroke cut); the
  **length** is the marked length plus the blade's mean sideways drift where it crosses the bar
  (the distance of the bar's centre from the blade's plane, against that at rest before the
  first stroke: the person clamps the bar with its mark under the blade, and the robot saws on
  the waste side of the mark, so the kerf does not shorten the part). The length tolerance of
  ±2 mm is a hand-sawn part's; the blade held by the hands' impedance drifts by about 1 mm.
- **Time and heat**: simulated time counts every settled reset (0.3 s) and frame (20 ms); the
  motor temperatures integrate the actuators' torques of every frame of the whole job in order
  (:mod:`latr.robot.thermal`), the peak is reported.
- **Teaching**: none during the job (the skills are learned); the report gives the teachings the
  skills took to learn, from their provenance.

Outputs: ``DIR/report.md`` (per part the measurements against the targets, strokes, simulated
time, peak motor temperature, teaching; pictures; the assembly instructions for the person),
``DIR/parts.json`` (the same numbers), ``DIR/*.png`` (pictures).
"""

from __future__ import annotations

import json
import math
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field, replace
from functools import partial
from pathlib import Path
from typing import Any

import numpy as np

from latr.experiments.figures import save_figure, subplots
from latr.experiments.files import check_writable_dir, write_text_atomic

SKILLS = ("kanna", "hacksaw")
"""The skills the job uses, by tool."""
SKILL_FILES = {"kanna": "kanna_skill.zip", "hacksaw": "hacksaw_skill.zip"}
"""File names of the shipped skills in ``latr/data/skills``."""
PROVENANCE = "skills.json"
"""Where the shipped skills came from (runs, their teaching counts, hashes)."""


class BookshelfError(ValueError):
    """A bookshelf job that cannot be run: bad settings, a part out of reach, a missing skill."""


@dataclass(frozen=True)
class PlateJob:
    """Shave the front edge of a plate (part B) ``depth`` deep over ``stretch``."""

    depth: float = 35e-6
    """Target depth planed off each bin of the edge [m] (a finishing shaving: the blade's 40 um
    protrusion, the sole seated)."""
    tolerance: float = 20e-6
    """Each bin of the stretch must lie within ``depth ± tolerance`` [m]: the simulated expert's
    band of a good shaving (15-55 um)."""
    flatness: float = 30e-6
    """Largest difference of depth over the stretch [m]."""
    stretch: tuple[float, float] = (0.30, 0.38)
    """World x range of the edge to plane [m]: 80 mm inside what one pull shaves (the mouth
    travels from x = 0.39 to 0.27 m; the speed ramps at its ends do not cut)."""
    max_strokes: int = 8
    """Strokes after which a plate whose stretch is not all planed is flagged [-]."""
    attempts: int = 2
    """Boards tried per plate before it is flagged [-]."""
    replan_step: float = 0.2e-3
    """Generate the offline motion again when the edge has come down this much [m]."""
    offset: tuple[float, float, float] = (0.0, 0.0, 0.0)
    """Placement of the board against the scene's [m] (world x, y, z)."""

    def __post_init__(self) -> None:
        _positive(self, ("depth", "tolerance", "flatness", "replan_step"))
        _counts(self, ("max_strokes", "attempts"))
        lo, hi = self.stretch
        if not lo < hi:
            raise BookshelfError(f"PlateJob.stretch must be (low, high), got {self.stretch!r}")
        if self.tolerance >= self.depth:
            raise BookshelfError("PlateJob.tolerance must be below its depth")


@dataclass(frozen=True)
class BarJob:
    """Cut a square bar (part A) through at ``angle`` to its axis, ``length`` long."""

    angle: float = 45.0
    """Target angle of the cut face to the bar's axis [deg] (paper IV-D: 45 degrees)."""
    angle_tolerance: float = 1.0
    """Largest error of the cut angle [deg]."""
    length: float = 0.250
    """Target length of the part at its long point [m] (the person's mark)."""
    length_tolerance: float = 2.0e-3
    """Largest error of the length [m]: a hand-sawn part's ±2 mm (the kerf is 0.9 mm wide; the
    blade held by the hands' impedance drifts sideways by about a millimetre under the cutting
    forces)."""
    section: float = 0.030
    """Side of the square bar [m] (see the module docstring for why not 45 mm)."""
    placement_sd: float = 0.3
    """Standard deviation of the person's clamping angle [deg], drawn per bar."""
    max_strokes: int = 160
    """Strokes after which a bar not yet cut through is flagged [-]."""
    attempts: int = 2
    """Bars tried per part before it is flagged [-]."""
    replan_step: float = 0.005
    """Generate the offline motion again, lowered, when the kerf has deepened this much [m]."""
    offset: tuple[float, float, float] = (0.0, 0.0, 0.0)
    """Placement of the bar against the scene's [m] (world x, y, z)."""

    def __post_init__(self) -> None:
        _positive(self, ("angle", "angle_tolerance", "length", "length_tolerance", "section"))
        _positive(self, ("replan_step",))
        _counts(self, ("max_strokes", "attempts"))
        if not 10.0 <= self.angle <= 90.0:
            raise BookshelfError(f"BarJob.angle must lie in [10, 90] deg, got {self.angle!r}")
        if not (math.isfinite(self.placement_sd) and self.placement_sd >= 0):
            raise BookshelfError(f"BarJob.placement_sd must be >= 0, got {self.placement_sd!r}")


@dataclass(frozen=True)
class BookshelfConfig:
    """The job: two plates, two bars, the skills, the seed."""

    plates: int = 2
    """Plates (B) to plane (paper: 2)."""
    bars: int = 2
    """Bars (A) to cut (paper: 2)."""
    plate: PlateJob = field(default_factory=PlateJob)
    """What a plate needs."""
    bar: BarJob = field(default_factory=BarJob)
    """What a bar needs."""
    seed: int = 0
    """The only source of randomness (episode seeds, the person's clamping)."""
    kanna_skill: str | None = None
    """The kanna skill (an SB3 model ``.zip`` or a run's ``agent`` directory); None: the
    package's."""
    hacksaw_skill: str | None = None
    """The hacksaw skill; None: the package's."""

    def __post_init__(self) -> None:
        for name in ("plates", "bars"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 0:
                raise BookshelfError(f"{name} must be an integer >= 0, got {value!r}")
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            raise BookshelfError(f"seed must be an integer >= 0, got {self.seed!r}")


def _positive(obj: Any, names: tuple[str, ...]) -> None:
    for name in names:
        value = getattr(obj, name)
        if not (isinstance(value, int | float) and math.isfinite(value) and value > 0):
            raise BookshelfError(f"{type(obj).__name__}.{name} must be > 0, got {value!r}")


def _counts(obj: Any, names: tuple[str, ...]) -> None:
    for name in names:
        value = getattr(obj, name)
        if isinstance(value, bool) or not isinstance(value, int) or value < 1:
            raise BookshelfError(f"{type(obj).__name__}.{name} must be an integer >= 1")


# ---- skills ---------------------------------------------------------------------------------
Skill = Callable[[np.ndarray], int]
"""A learned skill: the state to the action (the press changes)."""


def package_skill(tool: str) -> Path:
    """The shipped skill file of ``tool`` (``kanna`` or ``hacksaw``)."""
    from importlib.resources import files

    return Path(str(files("latr") / "data" / "skills" / SKILL_FILES[tool]))


def skill_provenance() -> dict[str, Any]:
    """Where the shipped skills came from (``latr/data/skills/skills.json``), or {}."""
    file = package_skill("kanna").with_name(PROVENANCE)
    return json.loads(file.read_text()) if file.is_file() else {}


def _load_model(tool: str, path: str | Path | None, env: Any | None) -> Any:
    """The saved agent of a skill (checked against ``env``'s spaces unless None)."""
    from latr.learners.sb3 import LATRError, load_model_file

    file = package_skill(tool) if path is None else Path(path)
    if file.is_dir():
        file = file / "model.zip"
    hint = (
        f"give --{tool}-skill a model trained on the {tool} (a run's agent/model.zip, e.g. from "
        f"`latr reproduce {'kanna' if tool == 'kanna' else 'hacksaw'} --out DIR`)"
    )
    if not file.is_file():
        raise BookshelfError(f"no {tool} skill at {file}; {hint}")
    try:
        return load_model_file(file, env=env, device="cpu")
    except (LATRError, ValueError, KeyError) as err:
        raise BookshelfError(f"the {tool} skill {file} cannot be used: {err}; {hint}") from err


def skill_observes_plan(tool: str, path: str | Path | None) -> bool:
    """Whether a skill was trained with the plan in its state (``observe_plan``).

    Told by the size of its state: the paper's 20 values, or 23 with the plan's. A file that
    does not say (an archive of SB3's own ``save``, whose spaces are pickles) is taken for the
    paper's state; :func:`load_skill` then checks it against the environment.
    """
    from latr.envs.tools.base import HISTORY, N_FEATURES

    try:
        shape = _load_model(tool, path, None).observation_space.shape
    except BookshelfError:
        return False
    return bool(shape) and int(shape[0]) == HISTORY * N_FEATURES + 3


def load_skill(tool: str, path: str | Path | None, env: Any) -> Skill:
    """The greedy policy of a saved agent, checked against ``env``'s spaces.

    Raises:
        BookshelfError: the file is missing or not a model for this environment; the message
            says how to make one.
    """
    model = _load_model(tool, path, env)

    def act(obs: np.ndarray) -> int:
        action, _ = model.predict(obs, deterministic=True)
        return int(action)

    return act


# ---- the job's records ----------------------------------------------------------------------
@dataclass
class Part:
    """One finished (or flagged) part: what was measured against what was wanted."""

    name: str
    kind: str
    attempt: int
    ok: bool
    strokes: int
    falls: int
    sim_time_s: float
    wall_time_s: float
    measurements: dict[str, float]
    targets: dict[str, str]
    problems: list[str] = field(default_factory=list)
    earlier: list[str] = field(default_factory=list)
    teachings: int = 0
    picture: str = ""
    profile: list[float] = field(default_factory=list)


class Shop:
    """The robot's working session: simulated time and the torques of every frame, in order."""

    def __init__(self) -> None:
        self.sim_time = 0.0
        self.torques: list[np.ndarray] = []
        self.names: tuple[str, ...] = ()
        self.limits: np.ndarray | None = None

    def stroke(
        self, env: Any, act: Skill, seed: int, mark: np.ndarray | None = None
    ) -> dict[str, Any]:
        """One stroke of ``env`` played by ``act``.

        Returns:
            The last frame's info plus the blade's mean heading over the stroke (``yaw``
            [rad]); with a ``mark`` (a point on the floor [m]), the mean distance of the mark
            from the blade's plane over the stroke (``side`` [m]) and at rest before it
            (``side_start`` [m]): where the blade crosses the work piece.
        """
        import mujoco

        from latr.robot import humanoid

        sim = env.sim
        if self.limits is None:
            self.names = tuple(sim.model.actuator(a).name for a in range(sim.model.nu))
            self.limits = humanoid.torque_limits(sim.model, self.names)
        site = mujoco.mj_name2id(sim.model, mujoco.mjtObj.mjOBJ_SITE, "tool_edge")
        obs, _ = env.reset(seed=seed)
        start = self._side(sim.data, site, mark)
        self.sim_time += sim.config.settle_ticks * sim.config.timestep
        yaw, side = [], []
        info: dict[str, Any] = {}
        done = False
        while not done:
            obs, _, terminated, truncated, info = env.step(act(obs))
            done = terminated or truncated
            self.sim_time += env.config.frame_dt
            self.torques.append(np.asarray(sim.data.actuator_force, dtype=float).copy())
            rot = sim.data.site_xmat[site].reshape(3, 3)
            yaw.append(math.atan2(rot[1, 0], rot[0, 0]))
            side.append(self._side(sim.data, site, mark))
        info = dict(info)
        info["yaw"] = float(np.mean(yaw))
        info["side"] = float(np.mean(side))
        info["side_start"] = start
        return info

    @staticmethod
    def _side(data: Any, site: int, mark: np.ndarray | None) -> float:
        if mark is None:
            return 0.0
        rot = data.site_xmat[site].reshape(3, 3)
        heading = math.atan2(rot[1, 0], rot[0, 0])
        normal = np.array([-math.sin(heading), math.cos(heading)])
        return float((mark - data.site_xpos[site][:2]) @ normal)

    def peak_temperature(self) -> tuple[float, str]:
        """Hottest motor over the session [deg C] and its actuator."""
        from latr.robot.thermal import ThermalParams, simulate_temperature

        if not self.torques or self.limits is None:
            return 25.0, ""
        params = ThermalParams.from_limits(self.limits, self.names)
        dt = self.sim_time / len(self.torques)  # resets' settling spread over the frames
        temps = simulate_temperature(np.array(self.torques), dt, params)
        peak = temps.max(axis=0)
        i = int(np.argmax(peak))
        return float(peak[i]), self.names[i]


Progress = Callable[[str, int, int, str], None]
"""``progress(part, stroke, max_strokes, status)``."""


def _reach_error(what: str, err: Exception) -> BookshelfError:
    return BookshelfError(
        f"{what} is beyond the robot's reach (the offline motion generation failed: {err}); "
        "move the part closer (PlateJob.offset / BarJob.offset)"
    )


# ---- plates ---------------------------------------------------------------------------------
def _with_attempts(
    name: str, attempts: int, what: str, once: Callable[[int], Part], progress: Progress
) -> Part:
    """``once(attempt)`` until a part is within tolerance or the attempts are used up.

    The part returned is the last attempt's, its strokes, falls and times those of all
    attempts together, and its ``earlier`` says what went wrong with each earlier attempt.
    """
    earlier: list[Part] = []
    for attempt in range(1, attempts + 1):
        part = once(attempt)
        if part.ok or attempt == attempts:
            break
        earlier.append(part)
        progress(name, part.strokes, part.strokes, f"retry on a new {what} ({part.problems[0]})")
    for old in earlier:
        part.strokes += old.strokes
        part.falls += old.falls
        part.sim_time_s = round(part.sim_time_s + old.sim_time_s, 2)
        part.wall_time_s = round(part.wall_time_s + old.wall_time_s, 1)
        part.earlier.append(f"attempt {old.attempt}, another {what}: {'; '.join(old.problems)}")
    return part


def plane_plate(
    name: str, job: PlateJob, skill_path: str | None, seed: int, shop: Shop, progress: Progress
) -> Part:
    """Plane one plate's edge to ``job.depth`` (module docstring), retrying on a new board."""

    def once(attempt: int) -> Part:
        return _plane_once(name, job, skill_path, seed * 100 + attempt, shop, progress, attempt)

    return _with_attempts(name, job.attempts, "board", once, progress)


def plate_config(job: PlateJob, observe_plan: bool = False) -> Any:
    """The kanna environment's ``KannaConfig`` for a plate.

    The scene's board moved by ``job.offset`` and kept from stroke to stroke.
    """
    from latr.envs.tools.kanna import KannaConfig
    from latr.robot.processes.planer import PlanerConfig

    base = PlanerConfig()
    center = tuple(float(c + o) for c, o in zip(base.board_center, job.offset, strict=True))
    planer = replace(base, board_center=center, fit_scene=True)  # type: ignore[arg-type]
    return KannaConfig(planer=planer, keep_board=True, observe_plan=observe_plan)


def _plane_once(
    name: str,
    job: PlateJob,
    skill_path: str | None,
    seed: int,
    shop: Shop,
    progress: Progress,
    attempt: int,
) -> Part:
    from latr.envs.tools.kanna import KannaEnv, stroke_plan
    from latr.robot.motion import MotionError

    config = plate_config(job, skill_observes_plan("kanna", skill_path))
    top0 = config.planer.board_top
    try:
        plan = stroke_plan(config.stroke, config.sim.scene, top0, job.offset[:2])
    except MotionError as err:
        raise _reach_error(f"plate {name} at offset {job.offset}", err) from err
    env = KannaEnv(config)
    env.replan(plan)
    act = load_skill("kanna", skill_path, env)
    x = env.kanna.bin_x
    inside = (x >= job.stretch[0] + job.offset[0]) & (x <= job.stretch[1] + job.offset[0])
    if not inside.any():
        raise BookshelfError(f"PlateJob.stretch {job.stretch} holds no bin of the board")
    t0, sim0 = time.perf_counter(), shop.sim_time
    planned_at, strokes, falls, successes = 0.0, 0, 0, 0
    rng = np.random.default_rng(seed)
    depth = env.kanna.profile[inside]
    while strokes < job.max_strokes:
        lowered = float(env.kanna.profile[inside].mean())
        if lowered - planned_at >= job.replan_step:
            try:
                plan = stroke_plan(config.stroke, config.sim.scene, top0 - lowered, job.offset[:2])
            except MotionError as err:
                raise _reach_error(f"plate {name}'s edge {lowered * 1e3:.2f} mm down", err) from err
            env.replan(plan)
            planned_at = lowered
        info = shop.stroke(env, act, int(rng.integers(2**31)))
        strokes += 1
        falls += int(info["fell"])
        successes += int(bool(info.get("is_success")))
        depth = env.kanna.profile[inside]
        progress(
            name,
            strokes,
            job.max_strokes,
            f"edge {1e6 * depth.min():.0f}-{1e6 * depth.max():.0f} um",
        )
        if depth.max() > job.depth + job.tolerance or depth.min() >= job.depth - job.tolerance:
            break
    problems = []
    if depth.max() > job.depth + job.tolerance:
        problems.append(f"dug in: planed {1e6 * depth.max():.0f} um deep, over the tolerance")
    if depth.min() < job.depth - job.tolerance:
        problems.append(f"not all planed after {strokes} strokes ({1e6 * depth.min():.0f} um)")
    if np.ptp(depth) > job.flatness:
        problems.append(f"not flat: {1e6 * np.ptp(depth):.0f} um over the stretch")
    return Part(
        name=name,
        kind="plate",
        attempt=attempt,
        ok=not problems,
        strokes=strokes,
        falls=falls,
        sim_time_s=round(shop.sim_time - sim0, 2),
        wall_time_s=round(time.perf_counter() - t0, 1),
        measurements={
            "depth_mean_um": round(1e6 * float(depth.mean()), 1),
            "depth_min_um": round(1e6 * float(depth.min()), 1),
            "depth_max_um": round(1e6 * float(depth.max()), 1),
            "flatness_um": round(1e6 * float(np.ptp(depth)), 1),
            "stretch_mm": round(1e3 * float(inside.sum() * env.kanna.bin_width), 1),
            "strokes_judged_good": successes,
        },
        targets={
            "depth_um": f"{1e6 * job.depth:g} ± {1e6 * job.tolerance:g}",
            "flatness_um": f"<= {1e6 * job.flatness:g}",
        },
        problems=problems,
        profile=[round(1e6 * float(p), 2) for p in env.kanna.profile],
    )


# ---- bars -----------------------------------------------------------------------------------
def cut_bar(
    name: str, job: BarJob, skill_path: str | None, seed: int, shop: Shop, progress: Progress
) -> Part:
    """Cut one bar through at ``job.angle`` (module docstring), retrying on a new bar."""

    def once(attempt: int) -> Part:
        return _cut_once(name, job, skill_path, seed * 100 + attempt, shop, progress, attempt)

    return _with_attempts(name, job.attempts, "bar", once, progress)


def bar_saw_config(job: BarJob) -> Any:
    """The cutting model of a bar turned to ``job.angle`` on a packing block (module docstring)."""
    from latr.robot.processes.saw import SawConfig

    base = SawConfig()
    half = 0.5 * job.section
    along = half / math.sin(math.radians(job.angle))  # the cut's length along the stroke
    top = base.block_center[2] + base.block_half_size[2]  # the scene's bar top
    center = (
        base.block_center[0] + job.offset[0],
        base.block_center[1] + job.offset[1],
        top - half + job.offset[2],
    )
    return replace(base, block_center=center, block_half_size=(along, 0.15, half), fit_scene=True)


def _cut_once(
    name: str,
    job: BarJob,
    skill_path: str | None,
    seed: int,
    shop: Shop,
    progress: Progress,
    attempt: int,
) -> Part:
    from latr.envs.tools.hacksaw import HacksawConfig, HacksawEnv, stroke_plan
    from latr.robot.motion import MotionError

    saw = bar_saw_config(job)
    config = HacksawConfig(
        saw=saw,
        keep_kerf=True,
        fresh_cut_depth=2 * job.section,
        reward="oracle",
        observe_plan=skill_observes_plan("hacksaw", skill_path),
    )
    rng = np.random.default_rng(seed)
    placement = job.angle + float(rng.normal(0.0, job.placement_sd))

    def plan_at(depth: float) -> Any:
        offset = (job.offset[0], job.offset[1], job.offset[2] - depth)
        try:
            return stroke_plan(config.stroke, config.sim.scene, offset)
        except MotionError as err:
            raise _reach_error(f"bar {name}'s cut {depth * 1e3:.0f} mm deep", err) from err

    plan = plan_at(0.0)
    env = HacksawEnv(config)
    env.replan(plan)
    act = load_skill("hacksaw", skill_path, env)
    yaw0 = _plan_yaw(plan)
    mark = np.asarray(saw.block_center[:2], dtype=float)  # the bar's centre line on the floor
    side0: float | None = None  # the mark: under the blade at rest before the first stroke
    t0, sim0 = time.perf_counter(), shop.sim_time
    planned_at, strokes, falls = 0.0, 0, 0
    gains, yaws, sides = [], [], []
    while strokes < job.max_strokes and not env.saw.cut_through:
        if env.saw.depth - planned_at >= job.replan_step:
            planned_at = env.saw.depth
            env.replan(plan_at(planned_at))
        before = env.saw.depth
        info = shop.stroke(env, act, int(rng.integers(2**31)), mark)
        strokes += 1
        falls += int(info["fell"])
        gains.append(env.saw.depth - before)
        yaws.append(info["yaw"] - yaw0)
        side0 = info["side_start"] if side0 is None else side0
        sides.append(info["side"] - side0)
        progress(
            name,
            strokes,
            job.max_strokes,
            f"kerf {1e3 * env.saw.depth:.1f}/{1e3 * job.section:.0f} mm",
        )
    w = np.asarray(gains) if gains and sum(gains) > 0 else np.ones(max(len(gains), 1))
    yaw = float(np.average(yaws, weights=w)) if yaws else 0.0
    side = float(np.average(sides, weights=w)) if sides else 0.0
    angle = placement + math.degrees(yaw)
    length = job.length + side
    problems = []
    if not env.saw.cut_through:
        problems.append(f"not through after {strokes} strokes ({1e3 * env.saw.depth:.1f} mm)")
    if abs(angle - job.angle) > job.angle_tolerance:
        problems.append(f"angle {angle:.2f} deg, off by more than {job.angle_tolerance:g} deg")
    if abs(length - job.length) > job.length_tolerance:
        problems.append(f"length {1e3 * length:.2f} mm, off by more than tolerance")
    return Part(
        name=name,
        kind="bar",
        attempt=attempt,
        ok=not problems,
        strokes=strokes,
        falls=falls,
        sim_time_s=round(shop.sim_time - sim0, 2),
        wall_time_s=round(time.perf_counter() - t0, 1),
        measurements={
            "angle_deg": round(angle, 3),
            "placement_deg": round(placement, 3),
            "blade_yaw_deg": round(math.degrees(yaw), 3),
            "length_mm": round(1e3 * length, 3),
            "kerf_depth_mm": round(1e3 * env.saw.depth, 2),
            "cut_through": float(env.saw.cut_through),
            "cut_per_stroke_mm": round(1e3 * float(np.mean(gains)), 3) if gains else 0.0,
        },
        targets={
            "angle_deg": f"{job.angle:g} ± {job.angle_tolerance:g}",
            "length_mm": f"{1e3 * job.length:g} ± {1e3 * job.length_tolerance:g}",
            "cut": "through",
        },
        problems=problems,
        profile=[round(1e3 * g, 4) for g in np.cumsum(gains)],
    )


def _plan_yaw(plan: Any) -> float:
    import mujoco

    rot = np.empty(9)
    mujoco.mju_quat2Mat(rot, np.asarray(plan.tool_pose[0, 3:], dtype=float))
    return math.atan2(rot[3], rot[0])


# ---- the job --------------------------------------------------------------------------------
def build(
    out: str | Path, config: BookshelfConfig | None = None, show_progress: bool = True
) -> Path:
    """Run the job and write ``report.md``, ``parts.json`` and the pictures into ``out``.

    Raises:
        BookshelfError: a part out of the robot's reach, a missing or unusable skill, bad
            settings (nothing is written then, except pictures of parts already made).
    """
    config = config or BookshelfConfig()
    out = Path(out)
    check_writable_dir(out)
    out.mkdir(parents=True, exist_ok=True)
    shop = Shop()
    parts: list[Part] = []
    jobs: list[tuple[str, Callable[[Progress], Part]]] = []
    for i in range(config.plates):
        jobs.append((f"plate {i + 1}", partial(_plate_job, config, shop, i)))
    for i in range(config.bars):
        jobs.append((f"bar {i + 1}", partial(_bar_job, config, shop, i)))
    with _progress(show_progress, jobs) as progress:
        for _, job in jobs:
            parts.append(job(progress))
    peak, motor = shop.peak_temperature()
    for part in parts:
        part.picture = _picture(part, config, out)
    _picture_shelf(parts, config, out / "bookshelf.png")
    summary = {
        "config": asdict(config),
        "parts": [asdict(p) for p in parts],
        "sim_time_s": round(shop.sim_time, 2),
        "peak_motor_temperature_c": round(peak, 2),
        "hottest_motor": motor,
        "skills": skill_provenance(),
    }
    write_text_atomic(out / "parts.json", json.dumps(summary, indent=2))
    write_text_atomic(out / "report.md", report_markdown(summary, parts, config))
    return out


def _plate_job(config: BookshelfConfig, shop: Shop, i: int, progress: Progress) -> Part:
    seed = config.seed * 10 + i
    return plane_plate(f"plate {i + 1}", config.plate, config.kanna_skill, seed, shop, progress)


def _bar_job(config: BookshelfConfig, shop: Shop, i: int, progress: Progress) -> Part:
    seed = config.seed * 10 + 5 + i
    return cut_bar(f"bar {i + 1}", config.bar, config.hacksaw_skill, seed, shop, progress)


class _progress:
    """A rich progress bar per part (or plain lines), as a context manager."""

    def __init__(self, show: bool, jobs: list[tuple[str, Any]]) -> None:
        self.show, self.names = show, [n for n, _ in jobs]
        self.bar: Any = None
        self.tasks: dict[str, Any] = {}

    def __enter__(self) -> Progress:
        if self.show:
            from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn

            self.bar = Progress(
                TextColumn("{task.description:10s}"),
                BarColumn(),
                MofNCompleteColumn(),
                TextColumn("{task.fields[status]}"),
            )
            self.bar.__enter__()
        return self.update

    def update(self, part: str, stroke: int, total: int, status: str) -> None:
        if self.bar is None:
            return
        if part not in self.tasks:
            self.tasks[part] = self.bar.add_task(part, total=total, status="")
        self.bar.update(self.tasks[part], completed=stroke, status=status)

    def __exit__(self, *exc: Any) -> None:
        if self.bar is not None:
            self.bar.__exit__(*exc)


# ---- report ---------------------------------------------------------------------------------
def report_markdown(summary: dict[str, Any], parts: list[Part], config: BookshelfConfig) -> str:
    """``report.md``: the parts against their targets, the session, the pictures, the assembly."""
    ok = all(p.ok for p in parts)
    skills = summary.get("skills") or {}
    lines = [
        "# Bookshelf (paper IV-D)",
        "",
        f"Command: `latr bookshelf --out DIR --seed {config.seed}`. "
        + (
            "Every part is within its tolerance."
            if ok
            else "**Not every part is within its tolerance: see the flagged parts below.**"
        ),
        "",
        f"Session: {summary['sim_time_s']:.1f} s of simulated robot time, "
        f"{sum(p.strokes for p in parts)} strokes, {sum(p.falls for p in parts)} falls; peak motor "
        f"temperature {summary['peak_motor_temperature_c']:.1f} °C ({summary['hottest_motor']}). "
        "No teaching during the job (the skills are learned).",
        "",
        "| part | result | attempt | strokes | simulated time [s] | teachings | measured "
        "| target |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for p in parts:
        m = p.measurements
        if p.kind == "plate":
            measured = (
                f"edge planed {m['depth_min_um']:.0f}-{m['depth_max_um']:.0f} um deep (mean "
                f"{m['depth_mean_um']:.0f}) over {m['stretch_mm']:.0f} mm, flat to "
                f"{m['flatness_um']:.0f} um"
            )
            target = f"{p.targets['depth_um']} um, flat to {p.targets['flatness_um']} um"
        else:
            measured = (
                f"angle {m['angle_deg']:.2f}° (clamped at {m['placement_deg']:.2f}°, blade "
                f"{m['blade_yaw_deg']:+.2f}°), length {m['length_mm']:.2f} mm, "
                + ("through" if m["cut_through"] else f"kerf {m['kerf_depth_mm']:.1f} mm")
            )
            target = f"{p.targets['angle_deg']}°, {p.targets['length_mm']} mm, through"
        result = "within tolerance" if p.ok else "**FLAGGED**: " + "; ".join(p.problems)
        if p.earlier:
            result += " (" + "; ".join(p.earlier) + ")"
        lines.append(
            f"| {p.name} | {result} | {p.attempt} | {p.strokes} | {p.sim_time_s:.1f} | "
            f"{p.teachings} | {measured} | {target} |"
        )
    lines += ["", "## The skills", ""]
    for tool in SKILLS:
        info = skills.get(tool)
        path = config.kanna_skill if tool == "kanna" else config.hacksaw_skill
        if path is not None:
            lines.append(f"- {tool}: `{path}` (given on the command line).")
        elif info:
            line = (
                f"- {tool}: `{info.get('source')}`: {info.get('episodes')} episodes of learning "
                f"with {info.get('taught')} teachings ({info.get('requests')} requests)"
            )
            if info.get("made_by"):
                line += f", made by `{info['made_by']}`"
            lines.append(line + (f". Why this skill: {info['why']}." if info.get("why") else "."))
    lines += ["", "## The parts", ""]
    for p in parts:
        lines.append(f"![{p.name}]({p.picture})")
    lines += [
        "",
        "![the assembled bookshelf](bookshelf.png)",
        "",
        "## For the person: assembly with adhesive",
        "",
        "The robot hands over here (paper IV-D: a person assembles the parts with adhesive).",
        "",
        "1. Check the parts against the table above; do not use a flagged part.",
        "2. Lay plate 1 flat as the base, its planed edge to the front.",
        "3. Spread wood glue (PVA) on the 45° cut faces of bar 1 and bar 2 and stand each on the "
        "base, 40 mm from the base's ends, the bars leaning back at 45° and parallel.",
        "4. Glue plate 2 across the bars' upper faces as the back rest, its planed edge up.",
        "5. Clamp or weigh down for 30 minutes; let the glue cure for 24 hours before loading.",
        "",
    ]
    return "\n".join(lines)


def _picture(part: Part, config: BookshelfConfig, out: Path) -> str:
    """A figure of one part: the planed edge's profile, or the bar's cut and kerf progress."""
    file = f"{part.name.replace(' ', '_')}.png"
    fig, (ax, ax2) = subplots(1, 2, figsize=(10, 3.2))
    if part.kind == "plate":
        from latr.robot.processes.planer import PlanerConfig

        plate = config.plate
        pc = PlanerConfig()
        n = len(part.profile)
        x = pc.board_center[0] - pc.board_half_size[0] + (np.arange(n) + 0.5) * pc.board_length / n
        ax.plot(1e3 * x, -np.asarray(part.profile), "-", color="saddlebrown", label="edge")
        ax.axhspan(
            -1e6 * (plate.depth + plate.tolerance),
            -1e6 * (plate.depth - plate.tolerance),
            color="green",
            alpha=0.2,
            label="target",
        )
        ax.axvspan(
            1e3 * plate.stretch[0], 1e3 * plate.stretch[1], color="gray", alpha=0.1, label="stretch"
        )
        ax.set(
            xlabel="world x along the board [mm]",
            ylabel="edge height [um]",
            title=f"{part.name}: the planed edge",
        )
        ax.legend(fontsize=7)
        # the plate seen from its end, the shaving taken off its top edge (drawn 100x deeper)
        d = part.measurements["depth_mean_um"]
        ax2.add_patch(_rect(0, 0, 12, 45, "burlywood"))
        ax2.add_patch(_rect(0, 45, 12, 100 * d * 1e-3, "white", hatch="//"))
        ax2.set(xlim=(-5, 17), ylim=(-2, 50), aspect="equal")
        ax2.set_title(f"end view: {d:.0f} um shaved off (drawn 100x)", fontsize=9)
        ax2.set_xlabel("mm")
    else:
        job = config.bar
        ax.plot(np.arange(1, len(part.profile) + 1), part.profile, color="steelblue")
        ax.axhline(1e3 * job.section, color="gray", ls="--", lw=1, label="through")
        ax.set(xlabel="stroke", ylabel="kerf depth [mm]", title=f"{part.name}: the cut")
        ax.legend(fontsize=7)
        a = math.radians(part.measurements["angle_deg"])
        s = 1e3 * job.section
        length = part.measurements["length_mm"]
        dx = s / math.tan(a)
        poly = [(0, 0), (length, 0), (length - dx, s), (0, s)]  # top view, cut at the right end
        from matplotlib.patches import Polygon

        ax2.add_patch(Polygon(poly, closed=True, color="burlywood"))
        ax2.set(
            xlim=(-10, length + 10),
            ylim=(-10, s + 10),
            aspect="equal",
            title=f"top view: {length:.1f} mm, cut at {part.measurements['angle_deg']:.1f}°",
        )
        ax2.set_xlabel("mm")
    fig.tight_layout()
    save_figure(fig, out / file)
    return file


def _rect(x: float, y: float, w: float, h: float, color: str, hatch: str | None = None) -> Any:
    from matplotlib.patches import Rectangle

    return Rectangle((x, y), w, h, facecolor=color, edgecolor="k", hatch=hatch, lw=0.8)


def _picture_shelf(parts: list[Part], config: BookshelfConfig, path: Path) -> None:
    """The assembled shelf as the instructions describe it (side view, the measured parts)."""
    from matplotlib.patches import Polygon

    fig, ax = subplots(figsize=(6, 4.5))
    plates = [p for p in parts if p.kind == "plate"]
    bars = [p for p in parts if p.kind == "bar"]
    ax.add_patch(_rect(0, 0, 320, 12, "burlywood"))  # plate 1, the base
    s = 1e3 * config.bar.section
    for i, bar in enumerate(bars[:2]):
        length = bar.measurements["length_mm"]
        a = math.radians(bar.measurements["angle_deg"])
        u = np.array([math.cos(a), math.sin(a)])
        p0 = np.array([40.0 + 6 * i, 12.0])
        p1 = p0 + np.array([s / math.sin(a), 0.0])  # the 45 deg cut face on the base
        corners = [p0, p1, p1 + length * u, p0 + length * u]
        ax.add_patch(
            Polygon(corners, closed=True, facecolor="peru", edgecolor="k", alpha=0.9 - 0.4 * i)
        )
    if len(plates) > 1 and bars:
        a = math.radians(bars[0].measurements["angle_deg"])
        length = bars[0].measurements["length_mm"]
        u = np.array([math.cos(a), math.sin(a)])
        n = np.array([-math.sin(a), math.cos(a)])  # out of the bars' upper face
        p0 = np.array([40.0, 12.0]) + 0.25 * length * u
        back = [p0, p0 + 0.75 * length * u, p0 + 0.75 * length * u + 12 * n, p0 + 12 * n]
        ax.add_patch(Polygon(back, closed=True, facecolor="burlywood", edgecolor="k"))
    ax.set(xlim=(-20, 360), ylim=(-20, 260), aspect="equal", xlabel="mm", ylabel="mm")
    ax.set_title(
        "the bookshelf, side view: base plate, bars at the cut angle, back rest", fontsize=9
    )
    fig.tight_layout()
    save_figure(fig, path)


__all__ = [
    "BarJob",
    "BookshelfConfig",
    "BookshelfError",
    "Part",
    "PlateJob",
    "build",
    "load_skill",
    "package_skill",
]
