"""Hacksaw cutting a softwood bar across the grain: chip formation, friction, kerf depth.

The process model of the hacksaw task (paper IV-B): the blade of the ``workbench`` scene's tool
cuts the wooden bar lying on the bench. It runs every physics tick in
:meth:`latr.robot.sim.ToolSim.add_tick_callback` and writes the tangential process force
(cutting + friction) on the tool body, so that the wrist F/T sensors feel it; it deepens the
kerf by the material it removes; and it records, per tick, what a sound synthesiser needs
(:class:`SawTrace`). Whether the robot cut, and how much, is answered by :attr:`SawProcess.depth`
and :attr:`SawProcess.removed_volume`, independently of any reward.

Geometry. The bar is an axis-aligned box (:attr:`SawConfig.block_center`,
:attr:`SawConfig.block_half_size`); the stroke runs along its x extent (the cut length
``L = 2 * half_size_x``, 45 mm: a cross-cut of a 45 mm square bar lying along y). The kerf is a
slot of width ``b`` (the blade's set width); its bottom is tracked as a depth profile ``d_i``
over ``K`` bins along the cut. The blade's cutting edge is the tool frame's x axis through the
``tool_edge`` site; teeth point to +x, so +x is the push (cutting) stroke.

Normal reaction. By default MuJoCo's own blade-wood contact carries the wood's normal reaction
``N``, moved down to the kerf bottom: :meth:`SawProcess.bind` makes that contact frictionless
(wood geom ``priority 1, condim 1``) and sets the wood geom's contact ``margin`` to
``-mean(d)``, so the blade sinks into the bar as the kerf deepens. This keeps the reaction an
implicit (stable) constraint and is also in force during :meth:`ToolSim.reset`'s settling ticks,
which run without tick callbacks. The model reads ``N`` from the constraint forces of the
previous tick and adds only tangential forces.

Per tick, with ``n_i`` teeth of pitch ``p`` in bin ``i`` (``n_e = sum n_i``):

1. **Load sharing**: the kerf bottom carries ``N`` like a Winkler foundation of total stiffness
   ``k_b = 48 E I / l^3`` (in-plane bending of the tensioned blade, the compliant part; the wood
   is much stiffer), so bin ``i`` carries ``q_i = k_b/K * max(0, c - g_i)`` where ``g_i`` is the
   blade edge's height above the local kerf bottom and ``c`` is set by ``sum q_i = N``
   (:func:`winkler_loads`). A blade pitched against the kerf bottom (one hand pressing harder)
   loads one end (unevenness); the kerf bottom, cut where the load is, wears in to the blade.
2. **Chip load** (uncut chip thickness) per tooth of bin ``i``, from its normal load
   ``f_i = q_i / n_i``: a tooth bites only above ``f_0 = sigma_perp * b * r_e`` (its rounded
   edge must crush the wood across the grain, else it skates), and the thrust of chip formation
   is ``k_n b h`` (specific normal force ``k_n``), so ``h*_i = eta (f_i - f_0)^+ / (k_n b)`` with
   ``eta = 1`` on the push and ``eta_pull`` on the pull (the teeth's backs burnish).
3. **Gullet clogging**: a gullet of area ``a_g p^2`` carries the chips of one pass through the
   engaged length ``L_e``; the chip saturates, ``h_i = h_g tanh(h*_i / h_g)`` with
   ``h_g = phi_g a_g p^2 / L_e``. Load not turned into chip packs sawdust against the kerf walls:
   side pressure ``N_wedge = chi sum_i n_i (f_i - f_0)^+ (1 - h_i / h*_i)``.
4. **Twist binding**: a blade rolled by ``phi`` or yawed by ``psi`` against the kerf touches both
   walls once ``|phi| min(d, H) + |psi| L_e - (b - t) > 0``; the walls then press with
   ``N_tilt = 2 k_s * interference``, ``k_s = 4 T / l`` (lateral stiffness of the blade under
   tension ``T``).
5. **Forces**: cutting ``F_c = k_c b sum_i n_i h_i`` (specific cutting force ``k_c``) and
   friction on ``N_f = N + N_wedge + N_tilt``, Stribeck-like
   ``mu(v) = mu_k + (mu_s - mu_k) exp(-(v / v_s)^2)``. Stick-slip (:func:`friction_step`): below
   ``v_stick`` (or on a velocity reversal) the teeth stick and hold the blade with a stiff
   spring-damper (pre-sliding); it breaks away when the hold exceeds ``mu_s N_f + F_c`` and then
   slides against ``mu(v) N_f + F_c``.
6. **Kerf**: while sliding, ``|v| / p`` teeth per second pass each point, each removing ``h_i``:
   ``dd_i/dt = h_i |v| / p``; the removed volume is ``V = b (L / K) sum_i d_i`` and the mean depth
   ``d = V / (b L)``.

Regimes per tick (:class:`SawRegime`): no contact, stuck, skating (mean chip below
:attr:`SawConfig.skate_chip`), binding (side pressure at least :attr:`SawConfig.binding_ratio`
of ``N``), cutting.

The pure functions (:func:`cut_forces`, :func:`friction_step`, :func:`saw_forces`,
:func:`winkler_loads`, :func:`linear_loads`) need no MuJoCo; :class:`SawProcess` is the tick
callback that reads the blade state from ``MjData`` and writes ``xfrc_applied``.

Example::

    sim = ToolSim()
    saw = SawProcess()
    saw.attach(sim)              # before sim.reset(): the kerf bottom is then in place
    saw.reset(keep_kerf=False)   # uncut wood
    obs = sim.reset(seed=0)
    ...                          # sim.step_frame() as usual
    saw.depth, saw.removed_volume, saw.trace()
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import IntEnum
from typing import ClassVar, NamedTuple

import mujoco
import numpy as np

from latr.robot.processes import common

_INCH = 25.4e-3
"""One inch [m]."""


MARGIN_DEPTH = 0.010
"""Kerf depth [m] up to which the blade-wood contact follows the kerf by the wood geom's margin;
beyond it the wood geom is lowered (see :meth:`SawProcess.bind`)."""


class SawError(ValueError):
    """A bad saw configuration or a scene that lacks what the saw model needs."""


class SawRegime(IntEnum):
    """What the blade does in a tick."""

    NO_CONTACT = 0
    """The blade does not touch the kerf bottom."""
    STUCK = 1
    """Stick phase: the teeth hold the blade (static friction)."""
    SKATING = 2
    """The blade slides but (almost) no tooth bites: friction only."""
    CUTTING = 3
    """The teeth bite and remove chips."""
    BINDING = 4
    """Packed sawdust or a twisted blade presses on the kerf walls: high friction."""


@dataclass(frozen=True)
class SawConfig:
    """Blade, wood, friction and scene parameters of the hacksaw model.

    Blade data are those of a 300 mm bi-metal hand hacksaw blade of 24 teeth per inch
    (ISO 2336-1 dimensions); wood data those of dry (about 12 % moisture) Scots pine cut across
    the grain. Values marked *estimate* are engineering estimates within the literature range.
    """

    # ---------------------------------------------------------------- blade
    tooth_pitch: float = _INCH / 24
    """Tooth pitch ``p`` [m]: 24 TPI = 1.058 mm (blade marking; hacksaw blades come in 14, 18,
    24 and 32 TPI)."""
    blade_length: float = 0.300
    """Free blade length ``l`` between the frame's pins [m] (ISO 2336-1: 250 or 300 mm; the
    scene's blade geom is 0.30 m long)."""
    blade_height: float = 0.0125
    """Blade height ``H`` (tooth tip to back) [m] (ISO 2336-1: 12.5 mm)."""
    blade_thickness: float = 0.63e-3
    """Blade body thickness ``t`` [m] (ISO 2336-1: 0.63 mm)."""
    kerf_width: float = 0.90e-3
    """Kerf width ``b`` = set width of the teeth [m]. *Estimate*: wavy-set 24 TPI blades are set
    to about 0.8-0.95 mm over their 0.63 mm body."""
    blade_modulus: float = 200e9
    """Young's modulus ``E`` of the blade steel [Pa] (carbon/high-speed steel, 200-210 GPa)."""
    blade_tension: float = 1000.0
    """Blade tension ``T`` set by the frame [N]. *Estimate*: 100-150 MPa on the
    12.5 x 0.63 mm section (about 800-1200 N), typical of hand frames with a wing-nut
    tensioner."""
    edge_radius: float = 25e-6
    """Cutting-edge radius ``r_e`` of a tooth [m]. *Estimate*: new saw teeth have edge radii
    of roughly 10-30 um (cf. the optical edge-radius measurements of narrow-kerf sash-gang-saw
    teeth, PMC8658918); a used hacksaw blade is at the blunt end."""
    gullet_area_ratio: float = 0.35
    """Gullet area per tooth over ``p^2`` [-]. *Estimate* for the hacksaw's triangular tooth form
    (tooth height about 0.55 p)."""
    gullet_fill: float = 3.0
    """Solid chip area a gullet carries through the cut, over the gullet area [-]: sawdust
    bulks (loose about 2.5 x the solid wood), but it is compacted in the gullet and spills into
    the set clearance of a cross-cut. *Estimate*, the least certain number here: it sets the
    chip at which clogging starts (``h_g`` = 26 um for a 45 mm cut)."""
    # ---------------------------------------------------------------- wood
    specific_cutting_force: float = 40e6
    """Specific cutting force ``k_c`` (main force per chip cross-section; equals the specific
    cutting energy, 40 J/cm^3) [N/m^2] of softwood cut across the grain (90-90 mode) at chip
    thicknesses of 10-100 um. *Estimate* within the 30-80 N/mm^2 of Kivimaa-type data for pine
    (the specific cutting resistance ``K`` of ``F_c = a_p w_c K C...``, see Porankiewicz et al.,
    "Main and normal cutting forces by machining wood of Pinus sylvestris", BioResources)."""
    specific_thrust_force: float = 30e6
    """Specific normal (thrust) force ``k_n`` of chip formation [N/m^2]: the force pressing the
    tooth needs per chip cross-section. *Estimate*: normal/main force ratio 0.75 for the
    0-deg-rake hacksaw tooth at thin chips, where the edge radius drives the ratio up from the
    0.3-0.6 of sharp tools at thick chips."""
    crush_strength: float = 5.0e6
    """Compression strength of the wood perpendicular to the grain ``sigma_perp`` [Pa] (Scots
    pine: 4.7 MPa radial, 5.2 MPa tangential; Appl. Sci. 15, 10775, 2025): sets the load
    ``f_0`` below which a tooth skates."""
    pull_efficiency: float = 0.1
    """Chip of the pull stroke relative to the push at the same load ``eta_pull`` [-]. The teeth
    point forward; on the pull their backs (about 40-50 deg clearance) ride over the wood.
    *Estimate*."""
    wedge_factor: float = 1.0
    """Side pressure on the kerf walls per newton of load carried by packed sawdust ``chi``
    [-]. *Estimate*."""
    # ---------------------------------------------------------------- friction
    static_friction: float = 0.5
    """Static friction coefficient steel on dry wood ``mu_s`` [-] (tables of metal on wood:
    0.5 static, 0.3 kinetic; range 0.2-0.6)."""
    kinetic_friction: float = 0.3
    """Kinetic friction coefficient ``mu_k`` [-] (same tables; the scene's MuJoCo friction is
    0.35)."""
    stribeck_velocity: float = 0.005
    """Stribeck velocity ``v_s`` of the fall from static to kinetic friction [m/s].
    *Estimate* (dry friction: 1-10 mm/s)."""
    stick_velocity: float = 0.002
    """Speed below which the teeth stick ``v_stick`` [m/s]. *Estimate*."""
    stick_stiffness: float = 5e4
    """Tangential (pre-sliding) stiffness of the stuck teeth [N/m]: 0.4 mm of micro-slip at 20 N.
    *Estimate*, also bounded by the explicit force at 2 ms ticks (``k dt^2 / m < 1`` for the
    0.55 kg tool)."""
    stick_damping: float = 200.0
    """Damping of the stuck teeth [N s/m]. *Estimate*; bounded by the explicit force at 2 ms
    ticks (``c dt / m`` = 0.73 for the 0.55 kg tool, stable below 2)."""
    # ---------------------------------------------------------------- wood block
    block_center: tuple[float, float, float] = (0.40, 0.0, 0.7725)
    """Centre of the axis-aligned wood block, world [m] (the scene's ``wood`` geom: a 45 mm
    square bar on the 0.75 m high bench)."""
    block_half_size: tuple[float, float, float] = (0.0225, 0.15, 0.0225)
    """Half sizes of the block (x along the stroke, y along the bar, z up) [m]."""
    fit_scene: bool = False
    """Move and resize the scene's wood geom to ``block_center`` / ``block_half_size`` instead of
    only checking that they match: a bar presented otherwise than the scene's, e.g. turned by
    45 deg on the bench for a mitre, whose cut is ``45 mm / sin 45 deg`` = 63.6 mm long along
    the stroke (``latr bookshelf``)."""
    profile_bins: int = 16
    """Bins ``K`` of the kerf depth profile along the cut [-] (2.8 mm each for 45 mm)."""
    # ---------------------------------------------------------------- regimes
    skate_chip: float = 1e-6
    """A mean chip below this is skating [m]: thinner than a softwood cell wall (2-8 um), the
    teeth burnish rather than cut. *Classification threshold*."""
    binding_ratio: float = 0.25
    """Binding: side pressure at least this fraction of the normal force [-] (friction raised by
    25 % or more). *Classification threshold*."""
    # ---------------------------------------------------------------- scene
    tool_body: str = "tool"
    """Tool body of the scene (free body welded to the hands)."""
    edge_site: str = "tool_edge"
    """Site at the middle of the cutting edge; its frame is the tool frame."""
    blade_geom: str = "blade"
    """The blade's collision geom."""
    wood_geom: str = "wood"
    """The wood block's collision geom."""

    def __post_init__(self) -> None:
        positive = (
            "tooth_pitch",
            "blade_length",
            "blade_height",
            "blade_thickness",
            "kerf_width",
            "blade_modulus",
            "blade_tension",
            "edge_radius",
            "gullet_area_ratio",
            "gullet_fill",
            "specific_cutting_force",
            "specific_thrust_force",
            "crush_strength",
            "static_friction",
            "kinetic_friction",
            "stribeck_velocity",
            "stick_velocity",
            "stick_stiffness",
            "skate_chip",
            "binding_ratio",
        )
        for name in positive:
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise SawError(f"SawConfig.{name} must be finite and > 0, got {value!r}")
        for name in ("stick_damping", "wedge_factor"):
            if not getattr(self, name) >= 0:
                raise SawError(f"SawConfig.{name} must be >= 0, got {getattr(self, name)!r}")
        if self.kinetic_friction > self.static_friction:
            raise SawError(
                f"kinetic_friction ({self.kinetic_friction}) must not exceed static_friction "
                f"({self.static_friction})"
            )
        if not 0.0 <= self.pull_efficiency <= 1.0:
            raise SawError(f"pull_efficiency must be in [0, 1], got {self.pull_efficiency!r}")
        if self.kerf_width <= self.blade_thickness:
            raise SawError(
                f"kerf_width ({self.kerf_width}) must exceed blade_thickness "
                f"({self.blade_thickness}): the set makes the kerf wider than the blade"
            )
        if len(self.block_center) != 3 or len(self.block_half_size) != 3:
            raise SawError("block_center and block_half_size must have 3 entries (x, y, z)")
        if min(self.block_half_size) <= 0:
            raise SawError(f"block_half_size must be > 0, got {self.block_half_size!r}")
        if self.profile_bins < 2:
            raise SawError(f"profile_bins must be >= 2, got {self.profile_bins!r}")

    # ---------------------------------------------------------------- derived
    @property
    def bite_load(self) -> float:
        """Per-tooth normal load below which a tooth skates, ``f_0 = sigma_perp b r_e`` [N]."""
        return self.crush_strength * self.kerf_width * self.edge_radius

    @property
    def blade_stiffness(self) -> float:
        """In-plane bending stiffness of the blade at mid-span, ``48 E I / l^3`` [N/m].

        ``I = t H^3 / 12``; about 3.6e4 N/m for the default blade.
        """
        inertia = self.blade_thickness * self.blade_height**3 / 12.0
        return 48.0 * self.blade_modulus * inertia / self.blade_length**3

    @property
    def side_stiffness(self) -> float:
        """Lateral stiffness of the tensioned blade at mid-span, ``4 T / l`` [N/m]."""
        return 4.0 * self.blade_tension / self.blade_length

    @property
    def clearance(self) -> float:
        """Total side clearance of the blade body in the kerf, ``b - t`` [m]."""
        return self.kerf_width - self.blade_thickness

    @property
    def cut_length(self) -> float:
        """Length of the cut along the stroke, ``L`` [m]."""
        return 2.0 * self.block_half_size[0]

    @property
    def block_height(self) -> float:
        """Height of the block: the depth at which it is cut through [m]."""
        return 2.0 * self.block_half_size[2]

    @property
    def block_top(self) -> float:
        """World height of the block's top face [m]."""
        return self.block_center[2] + self.block_half_size[2]

    def gullet_chip(self, engaged_length: float) -> float:
        """Chip thickness at which the gullets fill over ``engaged_length`` [m], ``h_g``."""
        area = self.gullet_fill * self.gullet_area_ratio * self.tooth_pitch**2
        return area / max(engaged_length, self.tooth_pitch)


class SawTrace(NamedTuple):
    """Per-tick record of the cut for a sound synthesiser (same fields in :mod:`latr.sound`).

    Attributes:
        dt: tick length [s].
        velocity: ``[T]`` blade velocity along the stroke [m/s], + = push.
        normal_force: ``[T]`` total normal force blade-wood (kerf bottom) [N].
        chip: ``[T]`` mean uncut chip thickness per engaged tooth [m], 0 when skating or stuck.
        friction_force: ``[T]`` tangential friction force (magnitude, static while stuck) [N].
        cutting_force: ``[T]`` tangential cutting force (magnitude) [N].
        stuck: ``[T]`` bool, the blade is stuck (stick phase).
        tooth_pitch: tooth pitch [m].
    """

    dt: float
    velocity: np.ndarray
    normal_force: np.ndarray
    chip: np.ndarray
    friction_force: np.ndarray
    cutting_force: np.ndarray
    stuck: np.ndarray
    tooth_pitch: float


class CutForces(NamedTuple):
    """Chip and forces of one tick at a given load (:func:`cut_forces`).

    Attributes:
        chip: uncut chip thickness per tooth in each bin ``[K]`` [m].
        chip_mean: mean chip over the engaged teeth [m].
        cutting_force: tangential cutting force, magnitude [N].
        normal_force: normal force on the kerf bottom, ``N`` [N].
        side_force: normal force on the kerf walls (packed sawdust + twist) [N].
        friction_load: normal force that friction acts on, ``N + side_force`` [N].
        biting_fraction: fraction of the engaged teeth loaded above the bite load [-].
        clog: free chip over the gullet limit, load-weighted mean ``h* / h_g`` [-].
        engaged_teeth: number of engaged teeth ``n_e`` [-].
    """

    chip: np.ndarray
    chip_mean: float
    cutting_force: float
    normal_force: float
    side_force: float
    friction_load: float
    biting_fraction: float
    clog: float
    engaged_teeth: float


class FrictionState(NamedTuple):
    """State of the stick-slip friction between ticks.

    Attributes:
        stuck: the teeth hold the blade.
        presliding: elastic tangential displacement of the stuck teeth [m] (+ = pushed).
        velocity: blade velocity at the previous tick [m/s].
    """

    stuck: bool = False
    presliding: float = 0.0
    velocity: float = 0.0


# -------------------------------------------------------------------- pure core
def linear_loads(normal_force: float, n_bins: int, unevenness: float = 0.0) -> np.ndarray:
    """Normal force shared linearly over ``n_bins`` equal bins, heavier towards the last.

    Args:
        normal_force: total normal force ``N`` [N].
        n_bins: number of bins ``K``.
        unevenness: ``u`` in [0, 1]: bin loads ``~ 1 + u xi`` with ``xi`` from -1 to 1 over the
            bins (0: even, 1: triangular, the first end unloaded).

    Returns:
        Loads per bin ``[K]`` [N], summing to ``normal_force``.
    """
    if not 0.0 <= unevenness <= 1.0:
        raise SawError(f"unevenness must be in [0, 1], got {unevenness!r}")
    xi = (np.arange(n_bins) + 0.5) / n_bins * 2.0 - 1.0
    w = 1.0 + unevenness * xi
    return max(normal_force, 0.0) * w / w.sum()


def winkler_loads(gaps: np.ndarray, normal_force: float, bin_stiffness: float) -> np.ndarray:
    """Share a normal force over bins of a linear elastic foundation that may lift off.

    Bin ``i`` carries ``k max(0, c - g_i)``; the common penetration ``c`` makes the loads sum to
    ``normal_force``. Bins whose gap exceeds ``c`` carry nothing (lift-off).

    Args:
        gaps: height of the blade edge above the kerf bottom at each bin ``[K]`` [m] (only
            relative values matter).
        normal_force: total normal force [N].
        bin_stiffness: foundation stiffness per bin ``k`` [N/m].

    Returns:
        Loads per bin ``[K]`` [N].
    """
    g = np.asarray(gaps, dtype=float)
    out = np.zeros_like(g)
    if g.size == 0 or normal_force <= 0:
        return out
    order = np.argsort(g)
    gs = g[order]
    m = np.arange(1, gs.size + 1)
    c = (normal_force / bin_stiffness + np.cumsum(gs)) / m
    nxt = np.empty_like(gs)
    nxt[:-1] = gs[1:]
    nxt[-1] = np.inf
    k = int(np.argmax(c <= nxt))  # first contact set whose penetration level is consistent
    out[order] = bin_stiffness * np.maximum(c[k] - gs, 0.0)
    return out


def cut_forces(
    config: SawConfig,
    direction: int,
    loads: np.ndarray,
    teeth: np.ndarray,
    depth: float = 0.0,
    tilt: float = 0.0,
    yaw: float = 0.0,
) -> CutForces:
    """Chip, cutting force and friction load at given per-bin normal loads (no MuJoCo).

    Args:
        config: the saw.
        direction: +1 push (teeth cut), -1 pull.
        loads: normal load of each bin ``[K]`` [N].
        teeth: engaged teeth in each bin ``[K]`` [-].
        depth: kerf depth [m] (height of the kerf walls).
        tilt: roll of the blade out of the kerf plane [rad].
        yaw: angle of the blade to the kerf direction, in the horizontal plane [rad].

    Returns:
        The chip and forces (magnitudes).
    """
    if direction not in (1, -1):
        raise SawError(f"direction must be +1 (push) or -1 (pull), got {direction!r}")
    c = config
    q = np.maximum(np.asarray(loads, dtype=float), 0.0)
    n = np.maximum(np.asarray(teeth, dtype=float), 0.0)
    if q.shape != n.shape:
        raise SawError(f"loads {q.shape} and teeth {n.shape} must have the same shape")
    normal = float(q.sum())
    n_total = float(n.sum())
    if n_total <= 0.0 or normal <= 0.0:
        return CutForces(np.zeros_like(q), 0.0, 0.0, normal, 0.0, normal, 0.0, 0.0, n_total)
    eta = 1.0 if direction > 0 else c.pull_efficiency
    per_tooth = np.divide(q, n, out=np.zeros_like(q), where=n > 0)
    excess = np.maximum(per_tooth - c.bite_load, 0.0)
    free = eta * excess / (c.specific_thrust_force * c.kerf_width)
    engaged = n_total * c.tooth_pitch
    h_g = c.gullet_chip(engaged)
    chip = h_g * np.tanh(free / h_g)
    kept = np.divide(chip, free, out=np.ones_like(free), where=free > 0)
    wedge = c.wedge_factor * float((n * excess * (1.0 - kept)).sum())
    wall = min(max(depth, 0.0), c.blade_height)
    guide = min(1.0, max(depth, 0.0) / c.kerf_width)
    interference = abs(tilt) * wall + abs(yaw) * engaged * guide - c.clearance
    twist = 2.0 * c.side_stiffness * max(interference, 0.0)
    side = wedge + twist
    area = float((n * chip).sum())
    biting = float(n[excess > 0].sum()) / n_total
    clog = float((q * free).sum()) / (normal * h_g)
    return CutForces(
        chip=chip,
        chip_mean=area / n_total,
        cutting_force=c.specific_cutting_force * c.kerf_width * area,
        normal_force=normal,
        side_force=side,
        friction_load=normal + side,
        biting_fraction=biting,
        clog=clog,
        engaged_teeth=n_total,
    )


def saw_forces(
    config: SawConfig,
    velocity: float,
    normal_force: float,
    depth: float = 0.0,
    unevenness: float = 0.0,
    tilt: float = 0.0,
    yaw: float = 0.0,
    engaged_length: float | None = None,
) -> CutForces:
    """Chip and forces of a blade sliding at ``velocity`` under ``normal_force`` (no MuJoCo).

    The load is shared linearly over the engaged length (:func:`linear_loads`).

    Args:
        config: the saw.
        velocity: blade velocity along the stroke [m/s], + = push (0 counts as push).
        normal_force: normal force on the kerf bottom [N].
        depth: kerf depth [m].
        unevenness: load concentration towards one end, in [0, 1].
        tilt: roll of the blade in the kerf [rad].
        yaw: yaw of the blade against the kerf [rad].
        engaged_length: blade length in the cut [m] (default: the cut length).

    Returns:
        The chip and forces.
    """
    length = config.cut_length if engaged_length is None else engaged_length
    k = config.profile_bins
    teeth = np.full(k, length / config.tooth_pitch / k)
    loads = linear_loads(normal_force, k, unevenness)
    return cut_forces(config, 1 if velocity >= 0 else -1, loads, teeth, depth, tilt, yaw)


def friction_coefficient(config: SawConfig, velocity: float) -> float:
    """Stribeck-like sliding friction ``mu_k + (mu_s - mu_k) exp(-(v / v_s)^2)`` [-]."""
    c = config
    return c.kinetic_friction + (c.static_friction - c.kinetic_friction) * math.exp(
        -((velocity / c.stribeck_velocity) ** 2)
    )


def friction_step(
    config: SawConfig,
    state: FrictionState,
    velocity: float,
    friction_load: float,
    cutting_force: float,
    dt: float,
) -> tuple[float, float, FrictionState]:
    """One tick of stick-slip: the tangential forces on the blade and the next state.

    Sliding: ``-sign(v) (mu(v) N_f + F_c)``. The teeth stick when the speed falls below
    ``v_stick`` or the velocity reverses; stuck, they hold the blade with
    ``-k z - c v`` (``z`` the pre-sliding displacement) until that exceeds the break-away force
    ``mu_s N_f + F_c``, then the blade slips.

    Args:
        config: the saw.
        state: state after the previous tick.
        velocity: blade velocity along the stroke [m/s], + = push.
        friction_load: normal force friction acts on, ``N_f`` [N].
        cutting_force: cutting force of the chip in the drive direction, magnitude [N].
        dt: tick [s].

    Returns:
        ``(friction force, cutting force, state)``: signed forces on the blade along the
        stroke [N] (the cutting force is 0 while stuck; the friction force is then the static
        hold).
    """
    c = config
    load = max(friction_load, 0.0)
    cut = max(cutting_force, 0.0)
    if load <= 0.0 and cut <= 0.0:
        return 0.0, 0.0, FrictionState(False, 0.0, velocity)
    reversed_ = velocity * state.velocity < 0.0
    if state.stuck or abs(velocity) < c.stick_velocity or reversed_:
        z = state.presliding + velocity * dt if state.stuck else 0.0
        hold = -c.stick_stiffness * z - c.stick_damping * velocity
        if abs(hold) <= c.static_friction * load + cut:
            return hold, 0.0, FrictionState(True, z, velocity)
        sign = 1.0 if hold > 0 else -1.0  # break away: the force still opposes the drive
    else:
        sign = -1.0 if velocity > 0 else 1.0
    mu = friction_coefficient(c, velocity)
    return sign * mu * load, sign * cut, FrictionState(False, 0.0, velocity)


def regime_of(config: SawConfig, cut: CutForces, stuck: bool) -> SawRegime:
    """Classify a tick (see :class:`SawRegime`)."""
    if cut.normal_force <= 1e-9:
        return SawRegime.NO_CONTACT
    if stuck:
        return SawRegime.STUCK
    if cut.side_force >= config.binding_ratio * cut.normal_force:
        return SawRegime.BINDING
    if cut.chip_mean < config.skate_chip:
        return SawRegime.SKATING
    return SawRegime.CUTTING


class SawStep(NamedTuple):
    """Result of :meth:`SawProcess.step`: the tangential force on the blade and what it did.

    Attributes:
        force: signed tangential force on the blade along the stroke, friction + cutting [N].
        centroid: position of the normal-load centroid along the blade edge, from the edge
            site [m] (where the force acts).
        cut: chip and forces of the tick.
        regime: what the blade did.
    """

    force: float
    centroid: float
    cut: CutForces
    regime: SawRegime


# -------------------------------------------------------------------- MuJoCo wrapper
class SawProcess(common.ToolProcess):
    """The hacksaw process as a ToolSim tick callback; tracks the kerf and the trace.

    Args:
        config: saw parameters (default :class:`SawConfig`).
    """

    error: ClassVar[type[ValueError]] = SawError

    def __init__(self, config: SawConfig | None = None) -> None:
        self.config = c = config or SawConfig()
        x0 = c.block_center[0] - c.block_half_size[0]
        super().__init__(x0, c.cut_length, c.profile_bins)  # the profile: kerf depth per bin
        self.friction = FrictionState()
        self._ids: tuple[int, int, int, int] | None = None
        self._wood_margin = 0.0
        self._wood_pos = np.zeros(3)
        self._log: dict[str, list] = {}
        self._regimes: list[int] = []
        self.reset(keep_kerf=False)

    # ---------------------------------------------------------------- state
    @property
    def depth(self) -> float:
        """Mean kerf depth [m] (``removed_volume / (kerf_width * cut_length)``)."""
        return float(self.profile.sum()) / self.profile.size

    @property
    def removed_volume(self) -> float:
        """Wood removed so far [m^3]."""
        return float(self.config.kerf_width * self.bin_width * self.profile.sum())

    @property
    def cut_through(self) -> bool:
        """The kerf has reached the bottom of the block everywhere."""
        return bool(self.profile.min() >= self.config.block_height - 1e-9)

    def reset(self, keep_kerf: bool = False) -> None:
        """Reset the friction state and the trace; the wood to uncut unless ``keep_kerf``.

        Call it before :meth:`ToolSim.reset`, so that the reset's settling ticks find the kerf
        bottom where it is.
        """
        if not keep_kerf:
            self.profile = np.zeros(self.config.profile_bins)
        self.friction = FrictionState()
        self._sync_margin()
        self.trace_start()

    def trace_start(self) -> None:
        """Start a new trace (:meth:`trace` returns the ticks from here)."""
        self._log = {k: [] for k in ("velocity", "normal", "chip", "friction", "cutting")}
        self._log["stuck"] = []
        self._regimes = []

    def trace(self) -> SawTrace:
        """The per-tick trace since the last :meth:`reset` or :meth:`trace_start`."""
        lg = self._log
        return SawTrace(
            dt=self._dt,
            velocity=np.array(lg["velocity"], dtype=float),
            normal_force=np.array(lg["normal"], dtype=float),
            chip=np.array(lg["chip"], dtype=float),
            friction_force=np.array(lg["friction"], dtype=float),
            cutting_force=np.array(lg["cutting"], dtype=float),
            stuck=np.array(lg["stuck"], dtype=bool),
            tooth_pitch=self.config.tooth_pitch,
        )

    def regimes(self) -> np.ndarray:
        """Regime of each traced tick ``[T]`` (:class:`SawRegime` values)."""
        return np.array(self._regimes, dtype=int)

    # ---------------------------------------------------------------- scene
    def bind(self, model: mujoco.MjModel) -> None:
        """Look up the tool, blade and wood in ``model`` and set the blade-wood contact up.

        The wood geom's contact is made frictionless (priority 1 over the blade, condim 1):
        friction is this model's; its margin follows the kerf depth (beyond ``MARGIN_DEPTH``,
        its position does).

        Raises:
            SawError: a name is missing from the model (the message lists the valid ones) or
                the scene's wood geom does not match ``block_center``/``block_half_size``.
        """
        c = self.config
        obj = mujoco.mjtObj
        tool = common.lookup(model, obj.mjOBJ_BODY, c.tool_body, SawError)
        site = common.lookup(model, obj.mjOBJ_SITE, c.edge_site, SawError)
        blade = common.lookup(model, obj.mjOBJ_GEOM, c.blade_geom, SawError)
        wood = common.lookup(model, obj.mjOBJ_GEOM, c.wood_geom, SawError)
        fields = ("SawConfig", "block_center", "block_half_size")
        if self._model is not model:
            if c.fit_scene:
                common.fit_box(model, wood, c.block_center, c.block_half_size)
            self._wood_margin = float(model.geom_margin[wood])
            self._wood_pos = model.geom_pos[wood].copy()
        common.check_box(model, wood, c.block_center, c.block_half_size, SawError, fields)
        common.own_contact(model, wood, blade)
        self._model = model
        self._ids = (tool, site, blade, wood)
        self._dt = float(model.opt.timestep)
        self._sync_margin()

    def _sync_margin(self) -> None:
        if self._model is None or self._ids is None:
            return
        # the blade meets the wood at the kerf's bottom: the wood geom's margin follows the first
        # MARGIN_DEPTH of the kerf; deeper, the geom itself is lowered by the rest (a margin
        # deeper than the blade geom is tall would turn the box-box contact sideways)
        wood = self._ids[3]
        sink = min(self.depth, MARGIN_DEPTH)
        self._model.geom_margin[wood] = self._wood_margin - sink
        if self.depth > sink:
            self._model.geom_sameframe[wood] = 0  # else MuJoCo ignores geom_pos
        self._model.geom_pos[wood] = self._wood_pos - np.array([0.0, 0.0, self.depth - sink])

    def _normal_force(self, model: mujoco.MjModel, data: mujoco.MjData) -> float:
        """Normal force of the blade-wood contacts of the last step [N]."""
        assert self._ids is not None
        _, _, blade, wood = self._ids
        if data.ncon == 0:
            return 0.0
        sel = np.flatnonzero(common.contact_pairs(data, blade, wood))
        total = 0.0
        f6 = np.zeros(6)
        for i in sel:
            if data.contact.efc_address[i] >= 0:
                mujoco.mj_contactForce(model, data, int(i), f6)
                total += float(f6[0])
        return max(total, 0.0)

    # ---------------------------------------------------------------- per tick
    def tick(self, model: mujoco.MjModel, data: mujoco.MjData) -> None:
        """Tick callback: read the blade, step the process, write ``xfrc_applied`` on the tool."""
        if self._model is not model or self._ids is None:
            self.bind(model)
        assert self._ids is not None
        tool, site, _, _ = self._ids
        if self._rewound(data):
            self.friction = FrictionState()
        rot, origin, linear = common.site_motion(model, data, site)
        axis = rot[:, 0].copy()
        velocity = float(linear @ axis)
        normal = self._normal_force(model, data)
        tilt = math.asin(max(-1.0, min(1.0, float(rot[2, 1]))))
        yaw = math.asin(max(-1.0, min(1.0, float(rot[1, 0]))))
        out = self.step(origin, axis, velocity, normal, self._dt, tilt, yaw)
        fx, fy, fz = (out.force * axis).tolist()
        rx, ry, rz = (origin + out.centroid * axis - data.xipos[tool]).tolist()
        # force at the load centroid = force + torque (r x F) at the body's centre of mass
        new = np.array([fx, fy, fz, ry * fz - rz * fy, rz * fx - rx * fz, rx * fy - ry * fx])
        self._apply(data, tool, new)

    def step(
        self,
        origin: np.ndarray,
        axis: np.ndarray,
        velocity: float,
        normal_force: float,
        dt: float,
        tilt: float = 0.0,
        yaw: float = 0.0,
    ) -> SawStep:
        """Advance the process by one tick from the blade's state (no MuJoCo calls).

        Args:
            origin: middle of the cutting edge, world ``[3]`` [m].
            axis: unit vector along the blade towards the teeth's points (push), world ``[3]``.
            velocity: blade velocity along ``axis`` [m/s].
            normal_force: normal force of the kerf bottom on the blade [N].
            dt: tick [s].
            tilt: roll of the blade out of the kerf plane [rad].
            yaw: yaw of the blade against the kerf direction [rad].

        Returns:
            The tangential force on the blade, where it acts, and the chip/forces/regime. The
            kerf profile and the trace are updated.
        """
        c = self.config
        ax = float(axis[0]) if abs(float(axis[0])) > 1e-6 else 1e-6
        s = (self.bin_x - float(origin[0])) / ax  # position of each bin along the blade
        # bins under the blade that still have wood below the kerf
        under = (np.abs(s) <= 0.5 * c.blade_length) & (self.profile < c.block_height)
        teeth = np.where(under, self.bin_width / c.tooth_pitch, 0.0)
        gaps = float(origin[2]) + s * float(axis[2]) - (c.block_top - self.profile)
        loads = np.zeros_like(self.profile)
        if normal_force > 0 and under.any():
            k_bin = c.blade_stiffness / c.profile_bins
            loads[under] = winkler_loads(gaps[under], normal_force, k_bin)
        depth = self.depth
        st = self.friction
        if st.stuck:
            drive = st.presliding + velocity * dt
            direction = 1 if drive >= 0 else -1
        else:
            direction = 1 if velocity >= 0 else -1
        cut = cut_forces(c, direction, loads, teeth, depth, tilt, yaw)
        f_fric, f_cut, self.friction = friction_step(
            c, st, velocity, cut.friction_load, cut.cutting_force, dt
        )
        stuck = self.friction.stuck
        chip_mean = cut.chip_mean
        if stuck or cut.normal_force <= 0:
            chip_mean = 0.0
        else:
            removed = cut.chip * abs(velocity) * dt / c.tooth_pitch
            self.profile = np.minimum(self.profile + removed, c.block_height)
            self._sync_margin()
        regime = regime_of(c, cut, stuck)
        total = float(loads.sum())
        centroid = float((loads * s).sum() / total) if total > 0 else 0.0
        lg = self._log
        lg["velocity"].append(velocity)
        lg["normal"].append(cut.normal_force)
        lg["chip"].append(chip_mean if regime != SawRegime.SKATING else 0.0)
        lg["friction"].append(abs(f_fric))
        lg["cutting"].append(abs(f_cut))
        lg["stuck"].append(stuck)
        self._regimes.append(int(regime))
        return SawStep(f_fric + f_cut, centroid, cut, regime)
