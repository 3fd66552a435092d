"""Japanese planer (kanna) pulled over the edge of a board: seating, chip, forces, surface.

The process model of the planer task (paper IV-C): the ``planer`` scene's kanna shaves the top
(the edge) of a board standing on the bench. It runs every physics tick in
:meth:`latr.robot.sim.ToolSim.add_tick_callback`, writes the process forces on the tool body
(``data.xfrc_applied``), so that the wrist F/T sensors feel them, lowers the board's surface
profile by the material it removes, and records per tick what a judge (or a sound synthesiser)
needs (:class:`PlanerTrace`). Whether the robot planed, and how well, is answered by
:meth:`PlanerProcess.summary` (shaving length, mean thickness, skip share, dig-in, tear-out),
independently of any reward.

Geometry (tool frame: origin at the mouth, the middle of the blade's edge in the sole's plane;
x along the sole towards the head, away from the robot; z up). A kanna cuts on the *pull*,
towards the body (``v < 0``). The sole runs from ``-sole_tail`` (tail, right hand) to
``+sole_head`` (head, left hand); the blade's edge protrudes ``p`` (:attr:`PlanerConfig.protrusion`)
below it. The board's top is an axis-aligned strip (:attr:`PlanerConfig.board_center`,
:attr:`PlanerConfig.board_half_size`) of width ``b`` (its thickness, narrower than the 70 mm
blade: the shaving is ``b`` wide) tracked as a depth profile ``d_i`` over ``K`` bins.

Per tick:

1. **Load on the sole** (statics of the tool, the grips transmitting forces but no moments, as a
   hand on a kanna does): from the load-compensated wrist reactions ``r_h`` (the share of the
   wood's force each hand carries) at the grips ``(x_h, z_h)``, the wood's normal resultant is
   ``N = sum r_hz`` and it acts at ``x_c = [sum (x_h r_hz - z_h r_hx) + W (x_g - sum s_h x_h)] / N``
   (``W`` the tool's weight, ``x_g`` its centre of mass, ``s_h`` the hands' weight shares of the
   compensation). The pull at the grips, above the sole, against the resistance at the sole
   moves ``x_c`` towards the tail by ``sum z_h r_hx / N``: a kanna pulled without pressing its
   head lifts its head (the rule of thumb: press the front).
2. **Seating** (:func:`sole_seating`): the rigid sole on the board's surface layer, a Winkler bed
   of stiffness ``k = k_a b`` per unit length (``k_a`` :attr:`PlanerConfig.bed_modulus`), over the
   overlap ``[a, c]`` of sole and board. With ``e = x_c - (a + c)/2`` and ``l = c - a``, the
   sole sinks linearly, ``delta(x) = N / (k l) (1 + 12 e (x - m) / l^2)``, while ``|e| <= l/6``;
   beyond, it lifts off and bears on ``L_c = 3 (l/2 - |e|)`` from the loaded end,
   ``delta(x) = 2 N / (k L_c) (1 - s / L_c)`` (``s`` the distance from that end; negative
   ``delta`` is a gap). A resultant at or beyond the overlap's end tips the sole.
3. **Chip** (uncut chip thickness) at the mouth: ``h = p + delta(0) + d_ref - d_i`` (0 if
   negative) with the sole's reference depth ``d_ref`` (the least depth removed under the
   sole's overlap: the rigid sole rides on the highest surface) and ``d_i`` the depth already
   removed at the mouth: a seated sole on an unplaned (or evenly planed) edge gives the
   protrusion, a lifted one less (``h <= h_min``: the blade skips), a sole pressed into the
   surface more (``h >= h_dig``: the blade digs in); a hollow under the mouth is skimmed.
4. **Forces** of orthogonal cutting along the grain (90-0 mode, Kivimaa; Franz; McKenzie):
   cutting ``F_c = b (k_c h + f_c0)`` and thrust ``F_t = b (k_t h + f_t0)`` (``k_t`` negative for
   the kanna's 52 deg rake, which pulls the edge into the wood; the edge radius pushes it out
   with ``f_t0``), only on the pull with the mouth over wood; sole friction
   ``mu N tanh(v / v_s)`` (regularised Coulomb). All act on the tool: resistance along +x at the
   sole, thrust along z at the mouth.
5. **Grain** (:attr:`PlanerConfig.grain`): with the grain the splits ahead of the edge run up
   into the chip; against it (a Type I chip, Franz 1958) they run below the cut plane for chips
   over ``h_tear``: tear-out of depth ``t = c_s (h - h_tear) tan(phi)`` (``phi`` the slope of
   grain, ``c_s`` the split length per chip thickness).
6. **Surface**: the bins whose centres the mouth passed in the tick are cut to the edge's level,
   ``d_i = max(d_i, d_ref + h + t)`` (the surface left behind is :attr:`PlanerProcess.surface`).

Regimes per tick (:class:`PlanerRegime`): no contact, stalled (the tool rests or moves forward),
skipping, shaving, digging, tear-out.

The pure functions (:func:`sole_seating`, :func:`cutting_forces`, :func:`tear_depth`) need no
MuJoCo; :class:`PlanerProcess` is the tick callback that reads the tool state from ``MjData``
and writes ``xfrc_applied``.

Example::

    sim = ToolSim(SimConfig(scene="planer"), plan=plan)
    kanna = PlanerProcess()
    kanna.attach(sim)
    kanna.reset()                # fresh board
    obs = sim.reset(seed=0)
    ...                          # sim.step_frame() as usual
    kanna.summary(), kanna.surface
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import IntEnum
from typing import ClassVar, NamedTuple

import mujoco
import numpy as np

from latr.robot.processes import common

GRAINS = ("with", "against")
"""Valid values of :attr:`PlanerConfig.grain`."""


class PlanerError(ValueError):
    """A bad planer configuration or a scene that lacks what the planer model needs."""


class PlanerRegime(IntEnum):
    """What the kanna does in a tick."""

    NO_CONTACT = 0
    """The sole is off the board, or the mouth is not over the board."""
    STALLED = 1
    """The sole is on the board but the tool rests or moves forward (no cut on the push)."""
    SKIPPING = 2
    """Pulled, but the sole is lifted at the mouth: the edge rides over the wood (chip below
    ``min_chip``)."""
    SHAVING = 3
    """A continuous shaving of a thickness below ``dig_chip``."""
    DIGGING = 4
    """The sole is pressed into the surface at the mouth: a chip of ``dig_chip`` or more."""
    TEAR_OUT = 5
    """Against the grain with a thick chip: the wood splits below the cut plane."""


@dataclass(frozen=True)
class PlanerConfig:
    """Kanna, wood, contact and scene parameters of the planer model.

    The kanna is a 70 mm (sun-hachi) finishing plane with a white-oak block and the blade bedded
    at 38 deg; the wood is a dry softwood board (hinoki / pine, about 12 % moisture) planed
    along the grain. Values marked *estimate* are engineering estimates within the literature
    range.
    """

    # ---------------------------------------------------------------- kanna
    protrusion: float = 40e-6
    """Protrusion ``p`` of the blade's edge below the sole [m]: the chip of a seated sole.
    Finishing shavings of a kanna are 10-50 um, rough ones 0.1-0.2 mm (woodworking practice;
    the blade is set by tapping the head or the blade)."""
    sole_head: float = 0.08
    """Sole length ahead of the mouth, towards the head (kashira) [m] (the scene's ``dai``: the
    mouth about a third of the 270 mm block from the head)."""
    sole_tail: float = 0.19
    """Sole length behind the mouth, towards the tail [m] (the scene's ``dai``)."""
    blade_width: float = 0.070
    """Width of the blade's edge [m] (sun-hachi kanna: 70 mm blade)."""
    # ---------------------------------------------------------------- cutting (90-0 mode)
    specific_cutting_force: float = 35e6
    """Specific cutting force ``k_c`` [N/m^2] (cutting force per chip cross-section; equals the
    specific cutting energy, 35 J/cm^3) of softwood cut along the grain (90-0, planing) at chips
    of 20-100 um. *Estimate* within the 20-60 N/mm^2 of orthogonal-cutting data for pine and
    spruce (Kivimaa 1950, "Cutting force in woodworking", VTT Publ. 18; Franz 1958, "An analysis
    of the wood-cutting process", Univ. Michigan; the size effect raises it at thin chips)."""
    edge_cutting_force: float = 300.0
    """Cutting force per unit width of the edge radius at zero chip ``f_c0`` [N/m] (the
    intercept of Kivimaa's linear force-chip relation; 0.2-0.5 N/mm for sharp edges).
    *Estimate*."""
    thrust_ratio: float = -0.15
    """Thrust per cutting force of the chip ``k_t / k_c`` [-]. Negative: at rake angles above
    about 25 deg the chip pulls the edge into the wood (Franz 1958, 90-0 mode; McKenzie 1961,
    "Fundamental analysis of the wood-cutting process", Univ. Michigan); the kanna's rake is
    90 - 38 = 52 deg. *Estimate*."""
    edge_thrust_force: float = 200.0
    """Thrust per unit width of the edge radius at zero chip ``f_t0`` [N/m] (pushes the edge out
    of the wood; grows as the edge dulls). *Estimate*."""
    min_chip: float = 5e-6
    """Thinnest chip the edge forms [m]: thinner, the edge rides over the fibres (minimum chip of
    micro-cutting, 0.2-0.4 edge radii; a honed kanna edge has radii of 1-10 um, and 5 um is
    about a softwood cell wall). Below it the blade skips. *Classification threshold*."""
    dig_chip: float = 60e-6
    """Chip at which the blade digs in [m]: the edge is 20 um (50 %) deeper than set, the
    sole pressed into the surface at the mouth; the shaving thickens, the surface is left
    hollow and the pull stalls. *Classification threshold*."""
    # ---------------------------------------------------------------- grain
    grain: str = "with"
    """Planing ``with`` the grain (the fibres rise towards the direction of the pull: splits run
    into the chip) or ``against`` it (splits run below the cut plane: tear-out)."""
    grain_slope: float = math.radians(5.0)
    """Slope of the grain to the board's surface ``phi`` [rad] (straight-grained boards: 1-5 deg;
    1:12 = 4.8 deg is the usual structural limit)."""
    tear_chip: float = 25e-6
    """Chip over which the wood splits ahead of the edge against the grain ``h_tear`` [m]
    (Franz's Type I chip; a tight mouth breaks thinner chips before the split runs).
    *Estimate*."""
    split_factor: float = 20.0
    """Length of the split ahead of the edge per chip thickness ``c_s`` [-] (the chip breaks as
    a cantilever after 10-30 thicknesses). *Estimate*."""
    # ---------------------------------------------------------------- sole contact
    bed_modulus: float = 1.2e9
    """Stiffness of the board's surface layer per unit area ``k_a`` [Pa/m]: the rough, sawn
    surface (loose fibres, Rz 50-100 um) and the dai's oak sole compress about 0.1 mm under
    0.12 MPa. *Estimate*; the far stiffer bulk wood (E perpendicular 300-600 MPa) adds little.
    Sets how far a pressed sole sinks (``k = k_a b`` per unit length)."""
    friction: float = 0.3
    """Kinetic friction coefficient of the oak sole on the board ``mu`` [-] (wood on wood,
    dry: 0.25-0.5; tables of friction coefficients)."""
    friction_velocity: float = 0.005
    """Speed of the friction's regularisation ``v_s`` [m/s] (``tanh(v / v_s)``). *Estimate*."""
    stall_speed: float = 0.01
    """A pull slower than this is stalled [m/s] (a tenth of the stroke's mean speed).
    *Classification threshold*."""
    # ---------------------------------------------------------------- board
    board_center: tuple[float, float, float] = (0.34, 0.0, 0.7725)
    """Centre of the axis-aligned board, world [m] (the scene's ``board`` geom)."""
    board_half_size: tuple[float, float, float] = (0.16, 0.006, 0.0225)
    """Half sizes of the board (x along the stroke, y its thickness, z up) [m]: a 12 mm board
    320 mm long."""
    fit_scene: bool = False
    """Move and resize the scene's board geom to ``board_center`` / ``board_half_size`` instead of
    only checking that they match (a board placed elsewhere, ``latr bookshelf``)."""
    profile_bins: int = 64
    """Bins ``K`` of the surface profile along the board [-] (5 mm each)."""
    # ---------------------------------------------------------------- scene
    tool_body: str = "tool"
    """Tool body of the scene (free body welded to the hands)."""
    mouth_site: str = "tool_edge"
    """Site at the mouth (the middle of the blade's edge in the sole's plane): the tool frame."""
    sole_geom: str = "dai"
    """The block's collision geom (its bottom face is the sole)."""
    board_geom: str = "board"
    """The board's collision geom."""
    grip_sites: tuple[str, str] = ("tool_grip_r", "tool_grip_l")
    """Where the (right, left) hand holds the tool."""
    tool_share: tuple[float, float] = (0.5, 0.5)
    """Share of the tool's weight each hand's wrist reading is compensated for [-] (as the
    controller's)."""

    def __post_init__(self) -> None:
        positive = (
            "protrusion",
            "sole_head",
            "sole_tail",
            "blade_width",
            "specific_cutting_force",
            "min_chip",
            "dig_chip",
            "tear_chip",
            "bed_modulus",
            "friction_velocity",
            "stall_speed",
        )
        for name in positive:
            value = getattr(self, name)
            if not (isinstance(value, int | float) and math.isfinite(value) and value > 0):
                raise PlanerError(f"PlanerConfig.{name} must be finite and > 0, got {value!r}")
        for name in ("edge_cutting_force", "edge_thrust_force", "friction", "split_factor"):
            value = getattr(self, name)
            if not (isinstance(value, int | float) and math.isfinite(value) and value >= 0):
                raise PlanerError(f"PlanerConfig.{name} must be finite and >= 0, got {value!r}")
        if not (math.isfinite(self.thrust_ratio) and abs(self.thrust_ratio) <= 2.0):
            raise PlanerError(f"thrust_ratio must lie in [-2, 2], got {self.thrust_ratio!r}")
        if self.grain not in GRAINS:
            raise PlanerError(f"unknown grain {self.grain!r}; valid: {GRAINS}")
        if not 0.0 <= self.grain_slope < math.pi / 4:
            raise PlanerError(f"grain_slope must be in [0, pi/4) rad, got {self.grain_slope!r}")
        if not self.min_chip < self.protrusion < self.dig_chip:
            raise PlanerError(
                f"need min_chip < protrusion < dig_chip, got {self.min_chip!r}, "
                f"{self.protrusion!r}, {self.dig_chip!r} [m]"
            )
        if len(self.board_center) != 3 or len(self.board_half_size) != 3:
            raise PlanerError("board_center and board_half_size must have 3 entries (x, y, z)")
        if min(self.board_half_size) <= 0:
            raise PlanerError(f"board_half_size must be > 0, got {self.board_half_size!r}")
        if not (isinstance(self.profile_bins, int) and self.profile_bins >= 2):
            raise PlanerError(f"profile_bins must be an int >= 2, got {self.profile_bins!r}")
        share = self.tool_share
        if len(share) != 2 or min(share) < 0 or abs(sum(share) - 1.0) > 1e-9:
            raise PlanerError(f"tool_share must be 2 shares >= 0 summing to 1, got {share!r}")
        if len(self.grip_sites) != 2:
            raise PlanerError(f"grip_sites must name 2 sites (right, left), got {self.grip_sites}")

    # ---------------------------------------------------------------- derived
    @property
    def shaving_width(self) -> float:
        """Width of the shaving ``b`` [m]: the board's thickness, at most the blade's width."""
        return min(2.0 * self.board_half_size[1], self.blade_width)

    @property
    def bed_stiffness(self) -> float:
        """Winkler stiffness of the surface per unit sole length ``k = k_a b`` [N/m^2]."""
        return self.bed_modulus * self.shaving_width

    @property
    def board_length(self) -> float:
        """Length of the board's edge along the stroke [m]."""
        return 2.0 * self.board_half_size[0]

    @property
    def board_top(self) -> float:
        """World height of the board's top face (the uncut edge) [m]."""
        return self.board_center[2] + self.board_half_size[2]


class Seating(NamedTuple):
    """How the sole sits on the board (:func:`sole_seating`).

    Attributes:
        sink: sinking of the sole into the surface at the mouth ``delta(0)`` [m] (negative: the
            sole is lifted there by ``-sink``).
        contact_length: length of the sole bearing on the board ``[m]`` (0: tipped over).
        pressure: mean line load over the bearing length [N/m].
        eccentricity: ``e / l``, the resultant's offset from the overlap's middle per overlap
            length [-] (lift-off beyond ``±1/6``, tipping at ``±1/2``).
    """

    sink: float
    contact_length: float
    pressure: float
    eccentricity: float


class PlanerForces(NamedTuple):
    """Chip-formation forces of one tick (:func:`cutting_forces`), magnitudes on the tool.

    Attributes:
        cutting: cutting force against the motion ``F_c`` [N].
        thrust: thrust normal to the surface ``F_t`` [N] (+ pushes the edge out of the wood).
    """

    cutting: float
    thrust: float


class PlanerTrace(NamedTuple):
    """Per-tick record of the shaving (:meth:`PlanerProcess.trace`).

    Attributes:
        dt: tick length [s].
        velocity: ``[T]`` tool velocity along the sole [m/s] (- = pull, the cut).
        normal_force: ``[T]`` the wood's normal resultant on the sole ``N`` [N].
        centroid: ``[T]`` where it acts, tool x from the mouth [m].
        chip: ``[T]`` uncut chip thickness at the mouth [m] (0 when not cutting).
        tear: ``[T]`` tear-out depth below the cut plane [m].
        sink: ``[T]`` sole sinking at the mouth [m] (negative: lifted).
        cutting_force: ``[T]`` cutting force [N].
        thrust_force: ``[T]`` thrust [N].
        friction_force: ``[T]`` sole friction (magnitude) [N].
        mouth: ``[T]`` world x of the mouth [m].
        regime: ``[T]`` :class:`PlanerRegime` values.
    """

    dt: float
    velocity: np.ndarray
    normal_force: np.ndarray
    centroid: np.ndarray
    chip: np.ndarray
    tear: np.ndarray
    sink: np.ndarray
    cutting_force: np.ndarray
    thrust_force: np.ndarray
    friction_force: np.ndarray
    mouth: np.ndarray
    regime: np.ndarray


class PlanerSummary(NamedTuple):
    """Ground truth of the shaving since the last trace start (:meth:`PlanerProcess.summary`).

    Attributes:
        shaving_length: distance the mouth travelled while shaving (or digging, tearing) [m].
        longest_shaving: longest continuous run of shaving ticks [m].
        mean_thickness: mean chip over the cutting ticks [m] (0 if none).
        max_thickness: thickest chip [m].
        skip_share: share of the pulled ticks over the board that skipped [-].
        dig_share: share of the pulled ticks over the board that dug in [-].
        tear_share: share of the pulled ticks over the board that tore out [-].
        dug_in: any tick dug in.
        pulled_length: distance the mouth was pulled over the board [m].
        removed_volume: wood removed [m^3].
        regimes: share of all traced ticks per regime ``[6]`` (:class:`PlanerRegime` order).
    """

    shaving_length: float
    longest_shaving: float
    mean_thickness: float
    max_thickness: float
    skip_share: float
    dig_share: float
    tear_share: float
    dug_in: bool
    pulled_length: float
    removed_volume: float
    regimes: np.ndarray


# -------------------------------------------------------------------- pure core
def sole_seating(
    normal_force: float,
    centroid: float,
    overlap: tuple[float, float],
    stiffness: float,
    at: float = 0.0,
) -> Seating:
    """Sinking of a rigid sole on a Winkler bed that may lift off, at the point ``at``.

    Args:
        normal_force: the bed's resultant ``N`` [N] (<= 0: no contact).
        centroid: where it acts, ``x_c`` (sole coordinate, e.g. tool x from the mouth) [m].
        overlap: ``(a, c)``, the part of the sole over the bed [m], ``a < c``.
        stiffness: bed stiffness per unit length ``k`` [N/m^2].
        at: where to give the sinking (the mouth: 0) [m].

    Returns:
        :class:`Seating`; a resultant outside the overlap tips the sole (``contact_length`` 0,
        ``sink = -inf`` away from the loaded end).
    """
    a, c = overlap
    length = c - a
    if normal_force <= 0.0 or length <= 0.0:
        return Seating(-math.inf, 0.0, 0.0, 0.0)
    mid = 0.5 * (a + c)
    e = centroid - mid
    ecc = e / length
    if abs(e) <= length / 6.0:
        sink = normal_force / (stiffness * length) * (1.0 + 12.0 * e * (at - mid) / length**2)
        return Seating(sink, length, normal_force / length, ecc)
    reach = 3.0 * (0.5 * length - abs(e))
    if reach <= 0.0:  # the resultant at or beyond the end: the sole tips about it
        end = c if e > 0 else a
        return Seating(0.0 if at == end else -math.inf, 0.0, math.inf, ecc)
    end = c if e > 0 else a
    s = abs(at - end)
    sink = 2.0 * normal_force / (stiffness * reach) * (1.0 - s / reach)
    return Seating(sink, reach, normal_force / reach, ecc)


def cutting_forces(config: PlanerConfig, chip: float) -> PlanerForces:
    """Cutting and thrust force of a chip ``h`` over the shaving width (90-0 mode).

    ``F_c = b (k_c h + f_c0)``, ``F_t = b (k_t h + f_t0)`` with ``k_t = thrust_ratio k_c``
    (Kivimaa's linear relation of force and chip thickness). Zero chip: no cut, no force.
    """
    c = config
    if chip <= 0.0:
        return PlanerForces(0.0, 0.0)
    b = c.shaving_width
    f_c = b * (c.specific_cutting_force * chip + c.edge_cutting_force)
    f_t = b * (c.thrust_ratio * c.specific_cutting_force * chip + c.edge_thrust_force)
    return PlanerForces(f_c, f_t)


def tear_depth(config: PlanerConfig, chip: float) -> float:
    """Tear-out below the cut plane of a chip ``h`` [m]: ``c_s (h - h_tear)^+ tan(phi)``.

    Zero with the grain (the splits run up into the chip).
    """
    c = config
    if c.grain == "with" or chip <= c.tear_chip:
        return 0.0
    return c.split_factor * (chip - c.tear_chip) * math.tan(c.grain_slope)


def classify(config: PlanerConfig, chip: float, tear: float) -> PlanerRegime:
    """Regime of a pulled tick with the mouth over wood, from its chip and tear-out."""
    if chip <= config.min_chip:
        return PlanerRegime.SKIPPING
    if chip >= config.dig_chip:
        return PlanerRegime.DIGGING
    if tear > 0.0:
        return PlanerRegime.TEAR_OUT
    return PlanerRegime.SHAVING


class PlanerStep(NamedTuple):
    """Result of :meth:`PlanerProcess.step`.

    Attributes:
        resistance: force on the tool along tool x (friction + cutting; + towards the head) [N].
        thrust: force on the tool along tool z at the mouth [N].
        chip: chip thickness [m] (0 when not cutting).
        tear: tear-out depth [m].
        seating: how the sole sat.
        regime: what the kanna did.
    """

    resistance: float
    thrust: float
    chip: float
    tear: float
    seating: Seating
    regime: PlanerRegime


# -------------------------------------------------------------------- MuJoCo wrapper
class PlanerProcess(common.ToolProcess):
    """The kanna's shaving as a ToolSim tick callback; tracks the board's surface and a trace.

    Args:
        config: planer parameters (default :class:`PlanerConfig`).
    """

    error: ClassVar[type[ValueError]] = PlanerError

    def __init__(self, config: PlanerConfig | None = None) -> None:
        self.config = c = config or PlanerConfig()
        self.board_start = c.board_center[0] - c.board_half_size[0]
        """World x of the board's near end [m]."""
        super().__init__(self.board_start, c.board_length, c.profile_bins)  # depth planed per bin
        self._ids: tuple[int, int, int, int] = (-1, -1, -1, -1)
        self._grips = np.zeros((2, 3))
        self._sensor: tuple[list[int], list[int]] = ([], [])
        self._load = np.zeros((2, 3))
        self._weight_arm = 0.0
        self._weight = 0.0
        self._last_mouth: float | None = None
        self._log: dict[str, list[float]] = {}
        self.reset()

    # ---------------------------------------------------------------- state
    @property
    def surface(self) -> np.ndarray:
        """World height of the board's edge in each bin ``[K]`` [m] (the surface left behind)."""
        return self.config.board_top - self.profile

    @property
    def removed_volume(self) -> float:
        """Wood removed so far [m^3]."""
        return float(self.config.shaving_width * self.bin_width * self.profile.sum())

    @property
    def ticks(self) -> int:
        """Ticks traced since the last :meth:`trace_start`."""
        return len(self._log["regime"])

    def reset(self, keep_board: bool = False) -> None:
        """Reset the trace; the board to unplaned unless ``keep_board``."""
        if not keep_board:
            self.profile = np.zeros(self.config.profile_bins)
        self._last_mouth = None
        self.trace_start()

    def trace_start(self) -> None:
        """Start a new trace (:meth:`trace` and :meth:`summary` cover the ticks from here)."""
        keys = PlanerTrace._fields[1:]
        self._log = {k: [] for k in keys}

    def trace(self) -> PlanerTrace:
        """The per-tick trace since the last :meth:`reset` or :meth:`trace_start`."""
        lg = self._log
        arrays = {k: np.array(v, dtype=float) for k, v in lg.items()}
        arrays["regime"] = arrays["regime"].astype(int)
        return PlanerTrace(dt=self._dt, **arrays)

    def summary(self, trace: PlanerTrace | None = None) -> PlanerSummary:
        """Ground truth of ``trace`` (default: the ticks since the last trace start)."""
        tr = self.trace() if trace is None else trace
        return summarize(tr, self.removed_volume)

    # ---------------------------------------------------------------- scene
    def bind(self, model: mujoco.MjModel) -> None:
        """Look up the tool, sole, board and grips in ``model``; set the sole's contact up.

        Friction is this model's (the board geom gets priority over the sole and condim 1).

        Raises:
            PlanerError: a name is missing from the model (the message lists the valid ones) or
                the scene's board does not match ``board_center``/``board_half_size``.
        """
        c = self.config
        obj = mujoco.mjtObj
        tool = common.lookup(model, obj.mjOBJ_BODY, c.tool_body, PlanerError)
        site = common.lookup(model, obj.mjOBJ_SITE, c.mouth_site, PlanerError)
        sole = common.lookup(model, obj.mjOBJ_GEOM, c.sole_geom, PlanerError)
        board = common.lookup(model, obj.mjOBJ_GEOM, c.board_geom, PlanerError)
        grips = [common.lookup(model, obj.mjOBJ_SITE, g, PlanerError) for g in c.grip_sites]
        for sensor in ("rwrist_force", "lwrist_force"):
            common.lookup(model, obj.mjOBJ_SENSOR, sensor, PlanerError)
        fields = ("PlanerConfig", "board_center", "board_half_size")
        if c.fit_scene:
            common.fit_box(model, board, c.board_center, c.board_half_size)
        common.check_box(model, board, c.board_center, c.board_half_size, PlanerError, fields)
        # grips in the tool frame (mouth = origin): site positions relative to the mouth site
        rot_site = model.site_quat[site]
        mat = np.empty(9)
        mujoco.mju_quat2Mat(mat, rot_site)
        r_site = mat.reshape(3, 3)
        self._grips = np.stack(
            [r_site.T @ (model.site_pos[g] - model.site_pos[site]) for g in grips]
        )
        for g, gid in zip(c.grip_sites, grips, strict=True):
            if int(model.site_bodyid[gid]) != tool:
                raise PlanerError(f"grip site {g!r} is not on the tool body {c.tool_body!r}")
        # weight: the compensation removes share s_h at each grip; the rest acts at the CoM
        mass = float(model.body_subtreemass[tool])
        com = r_site.T @ (model.body_ipos[tool] - model.site_pos[site])
        share = np.asarray(c.tool_share, dtype=float)
        self._weight = mass * float(-model.opt.gravity[2])
        self._weight_arm = float(com[0] - share @ self._grips[:, 0])
        adr, ssite = [], []
        hands = []
        for sensor, hand in (("rwrist_force", "rhand"), ("lwrist_force", "lhand")):
            sid = model.sensor(sensor).id
            adr.append(int(model.sensor_adr[sid]))
            ssite.append(int(model.sensor_objid[sid]))
            hands.append(float(model.body_subtreemass[model.body(hand).id]))
        g = model.opt.gravity.copy()
        self._load = np.stack([(m_h + s * mass) * g for m_h, s in zip(hands, share, strict=True)])
        self._sensor = (adr, ssite)
        common.own_contact(model, board, sole)
        self._model = model
        self._ids = (tool, site, sole, board)
        self._dt = float(model.opt.timestep)

    def _in_contact(self, data: mujoco.MjData) -> bool:
        if data.ncon == 0:
            return False
        _, _, sole, board = self._ids
        return bool(common.contact_pairs(data, sole, board).any())

    def _reactions(self, data: mujoco.MjData, rot: np.ndarray) -> np.ndarray:
        """Load-compensated wrist reactions in the tool frame, (x, z) per hand ``[2, 2]`` [N]."""
        adr, ssite = self._sensor
        out = np.empty((2, 2))
        for i in range(2):
            r = data.site_xmat[ssite[i]].reshape(3, 3)
            f = -(r @ data.sensordata[adr[i] : adr[i] + 3]) - self._load[i]
            out[i, 0] = f @ rot[:, 0]
            out[i, 1] = f @ rot[:, 2]
        return out

    # ---------------------------------------------------------------- per tick
    def tick(self, model: mujoco.MjModel, data: mujoco.MjData) -> None:
        """Tick callback: read the tool, step the process, write ``xfrc_applied`` on the tool."""
        if self._model is not model:
            self.bind(model)
        tool, site, _, _ = self._ids
        if self._rewound(data):
            self._last_mouth = None
        rot, origin, linear = common.site_motion(model, data, site)
        velocity = float(linear @ rot[:, 0])
        contact = self._in_contact(data)
        if contact:
            r = self._reactions(data, rot)
            normal = float(r[:, 1].sum())
            moment = float(r[:, 1] @ self._grips[:, 0] - r[:, 0] @ self._grips[:, 2])
            moment += self._weight * self._weight_arm
            centroid = moment / normal if normal > 1e-6 else 0.0
        else:
            normal, centroid = 0.0, 0.0
        out = self.step(origin, rot[:, 0], velocity, normal, centroid, self._dt)
        # resistance along tool x acting at the sole's centroid, thrust along tool z at the mouth;
        # as force + torque (r x F) at the body's centre of mass (plain floats: every tick)
        ex, ez = rot[:, 0].tolist(), rot[:, 2].tolist()
        ox, oy, oz = (origin - data.xipos[tool]).tolist()
        fr, ft = out.resistance, out.thrust
        a = (ox + centroid * ex[0], oy + centroid * ex[1], oz + centroid * ex[2])
        fx = (fr * ex[0], fr * ex[1], fr * ex[2])
        fz = (ft * ez[0], ft * ez[1], ft * ez[2])
        new = np.array(
            [
                fx[0] + fz[0],
                fx[1] + fz[1],
                fx[2] + fz[2],
                a[1] * fx[2] - a[2] * fx[1] + oy * fz[2] - oz * fz[1],
                a[2] * fx[0] - a[0] * fx[2] + oz * fz[0] - ox * fz[2],
                a[0] * fx[1] - a[1] * fx[0] + ox * fz[1] - oy * fz[0],
            ]
        )
        self._apply(data, tool, new)

    def step(
        self,
        origin: np.ndarray,
        axis: np.ndarray,
        velocity: float,
        normal_force: float,
        centroid: float,
        dt: float,
    ) -> PlanerStep:
        """Advance the process by one tick from the tool's state (no MuJoCo calls).

        Args:
            origin: the mouth, world ``[3]`` [m].
            axis: the sole's x axis (towards the head), world unit ``[3]``.
            velocity: tool velocity along ``axis`` [m/s] (- = pull).
            normal_force: the wood's normal resultant on the sole ``N`` [N] (0: no contact).
            centroid: where it acts, along ``axis`` from the mouth [m].
            dt: tick [s].

        Returns:
            The forces on the tool and what it did; the surface profile and the trace are
            updated.
        """
        c = self.config
        ax = float(axis[0]) if abs(float(axis[0])) > 1e-6 else 1e-6
        mouth = float(origin[0])
        # the sole's overlap with the board, in sole coordinates (x from the mouth)
        lo = (self.board_start - mouth) / ax
        hi = (self.board_start + c.board_length - mouth) / ax
        a, b = max(min(lo, hi), -c.sole_tail), min(max(lo, hi), c.sole_head)
        over_board = min(lo, hi) < 0.0 < max(lo, hi)
        seating = Seating(-math.inf, 0.0, 0.0, 0.0)
        chip = tear = 0.0
        friction = 0.0
        forces = PlanerForces(0.0, 0.0)
        if normal_force <= 0.0 or b <= a:
            regime = PlanerRegime.NO_CONTACT
        else:
            seating = sole_seating(normal_force, centroid, (a, b), c.bed_stiffness, 0.0)
            friction = -c.friction * normal_force * math.tanh(velocity / c.friction_velocity)
            if not over_board:
                regime = PlanerRegime.NO_CONTACT
            elif velocity > -c.stall_speed:
                regime = PlanerRegime.STALLED
            else:
                # the bin the pull reaches next (its centre ahead of the mouth): still uncut
                i = math.floor((mouth - self.board_start) / self.bin_width - 0.5)
                i = min(max(i, 0), c.profile_bins - 1)
                d_ref = self._reference_depth(mouth, ax, a, b)
                raw = c.protrusion + seating.sink + d_ref - float(self.profile[i])
                chip = raw if raw > c.min_chip else 0.0
                tear = tear_depth(c, chip)
                regime = classify(c, chip, tear)
                forces = cutting_forces(c, chip)
                if chip > 0.0:
                    self._cut(mouth, velocity, dt, d_ref + chip + tear)
        self._last_mouth = mouth
        resistance = friction + forces.cutting  # the cut resists the pull: +x on the tool
        lg = self._log
        lg["velocity"].append(velocity)
        lg["normal_force"].append(normal_force)
        lg["centroid"].append(centroid)
        lg["chip"].append(chip)
        lg["tear"].append(tear)
        lg["sink"].append(seating.sink if math.isfinite(seating.sink) else -1.0)
        lg["cutting_force"].append(forces.cutting)
        lg["thrust_force"].append(forces.thrust)
        lg["friction_force"].append(abs(friction))
        lg["mouth"].append(mouth)
        lg["regime"].append(int(regime))
        return PlanerStep(resistance, forces.thrust, chip, tear, seating, regime)

    def _reference_depth(self, mouth: float, ax: float, a: float, b: float) -> float:
        """Least removed depth under the sole's overlap ``[a, b]``: where the sole rides [m]."""
        x0, x1 = sorted((mouth + a * ax, mouth + b * ax))
        i0 = max(int((x0 - self.board_start) / self.bin_width), 0)
        i1 = min(math.ceil((x1 - self.board_start) / self.bin_width), self.profile.size)
        return float(self.profile[i0:i1].min()) if i1 > i0 else 0.0

    def _cut(self, mouth: float, velocity: float, dt: float, depth: float) -> None:
        """Lower the bins whose centres the mouth passed this tick to ``depth`` [m]."""
        prev = self._last_mouth if self._last_mouth is not None else mouth - velocity * dt
        x0, x1 = sorted((prev, mouth))
        u0 = (x0 - self.board_start) / self.bin_width - 0.5
        u1 = (x1 - self.board_start) / self.bin_width - 0.5
        i0 = max(math.ceil(u0), 0)
        i1 = min(math.floor(u1) + 1, self.config.profile_bins)
        if i0 < i1:
            np.maximum(self.profile[i0:i1], depth, out=self.profile[i0:i1])


def summarize(trace: PlanerTrace, removed_volume: float = 0.0) -> PlanerSummary:
    """Ground truth of a trace (see :class:`PlanerSummary`)."""
    n = len(trace.velocity)
    counts = np.bincount(trace.regime, minlength=len(PlanerRegime))[: len(PlanerRegime)]
    shares = counts / max(n, 1)
    step = np.abs(trace.velocity) * trace.dt
    cutting = np.isin(
        trace.regime, (PlanerRegime.SHAVING, PlanerRegime.DIGGING, PlanerRegime.TEAR_OUT)
    )
    pulled = cutting | (trace.regime == PlanerRegime.SKIPPING)
    n_pulled = max(int(pulled.sum()), 1)
    run = best = 0.0
    for cut, d in zip(cutting.tolist(), step.tolist(), strict=True):
        run = run + d if cut else 0.0
        best = max(best, run)
    chips = trace.chip[cutting]
    return PlanerSummary(
        shaving_length=float(step[cutting].sum()),
        longest_shaving=best,
        mean_thickness=float(chips.mean()) if chips.size else 0.0,
        max_thickness=float(chips.max()) if chips.size else 0.0,
        skip_share=float((trace.regime == PlanerRegime.SKIPPING).sum()) / n_pulled,
        dig_share=float((trace.regime == PlanerRegime.DIGGING).sum()) / n_pulled,
        tear_share=float((trace.regime == PlanerRegime.TEAR_OUT).sum()) / n_pulled,
        dug_in=bool((trace.regime == PlanerRegime.DIGGING).any()),
        pulled_length=float(step[pulled].sum()),
        removed_volume=removed_volume,
        regimes=shares,
    )
