"""The kanna process model: seating, chip, forces, grain, surface profile, ToolSim hook."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from latr.robot import humanoid
from latr.robot.processes.planer import (
    PlanerConfig,
    PlanerError,
    PlanerProcess,
    PlanerRegime,
    cutting_forces,
    sole_seating,
    summarize,
    tear_depth,
)
from latr.robot.sim import SimConfig, ToolSim, stand_plan

CFG = PlanerConfig()
MOUTH_X = 0.40
"""World x of the mouth at the scene's start (the board spans 0.18-0.50)."""


def _origin(x: float = MOUTH_X) -> np.ndarray:
    return np.array([x, 0.0, CFG.board_top])


X_AXIS = np.array([1.0, 0.0, 0.0])


# ------------------------------------------------------------------ config and errors
def test_config_values_and_derived_quantities() -> None:
    assert CFG.shaving_width == pytest.approx(0.012)  # the board, narrower than the blade
    assert CFG.bed_stiffness == pytest.approx(1.2e9 * 0.012)
    assert CFG.board_length == pytest.approx(0.32)
    assert CFG.board_top == pytest.approx(0.795)
    wide = PlanerConfig(board_half_size=(0.16, 0.05, 0.0225))
    assert wide.shaving_width == pytest.approx(0.070)  # a board wider than the blade


def test_every_config_field_has_a_docstring(fields_documented) -> None:
    fields_documented(PlanerConfig)


@pytest.mark.parametrize(
    ("change", "words"),
    [
        ({"protrusion": -1e-6}, "protrusion"),
        ({"protrusion": 80e-6}, "min_chip < protrusion < dig_chip"),
        ({"grain": "across"}, "valid: ('with', 'against')"),
        ({"grain_slope": 1.0}, "grain_slope"),
        ({"friction": -0.1}, "friction"),
        ({"bed_modulus": math.nan}, "bed_modulus"),
        ({"thrust_ratio": 5.0}, "thrust_ratio"),
        ({"profile_bins": 1}, "profile_bins"),
        ({"board_half_size": (0.1, 0.0, 0.02)}, "board_half_size"),
        ({"tool_share": (0.7, 0.7)}, "tool_share"),
    ],
)
def test_bad_config_gives_a_clear_error(change: dict, words: str) -> None:
    with pytest.raises(PlanerError) as err:
        PlanerConfig(**change)
    assert words in str(err.value)


# ------------------------------------------------------------------ pure core
def test_a_centred_load_sinks_the_sole_evenly_and_an_offset_one_tilts_it() -> None:
    k, overlap = CFG.bed_stiffness, (-0.19, 0.08)
    mid, length = -0.055, 0.27
    even = sole_seating(20.0, mid, overlap, k, at=0.0)
    assert even.sink == pytest.approx(20.0 / (k * length))
    assert even.contact_length == pytest.approx(length) and even.eccentricity == 0.0
    # within the middle third: linear, more under the loaded side
    head = sole_seating(20.0, mid + 0.03, overlap, k, at=0.0)
    tail = sole_seating(20.0, mid - 0.03, overlap, k, at=0.0)
    assert head.sink > even.sink > tail.sink > 0
    # beyond it the sole lifts off at the far side: the mouth (near the head) is lifted
    lifted = sole_seating(20.0, -0.17, overlap, k, at=0.0)
    assert lifted.contact_length == pytest.approx(3 * (0.135 - 0.115))
    assert lifted.sink < -CFG.protrusion  # more than the blade's protrusion: it skips
    # a resultant at the end tips the sole, no load no contact
    assert sole_seating(20.0, -0.19, overlap, k).sink == -math.inf
    assert sole_seating(0.0, mid, overlap, k).sink == -math.inf


def test_cutting_and_thrust_forces_are_linear_in_the_chip() -> None:
    assert cutting_forces(CFG, 0.0) == (0.0, 0.0)
    f1, f2 = cutting_forces(CFG, 20e-6), cutting_forces(CFG, 40e-6)
    b = CFG.shaving_width
    assert f2.cutting - f1.cutting == pytest.approx(b * CFG.specific_cutting_force * 20e-6)
    assert f1.cutting == pytest.approx(b * (35e6 * 20e-6 + 300.0))  # 12 N at 20 um
    assert f2.thrust < f1.thrust  # the 52 deg rake pulls the edge in as the chip thickens


def test_tear_out_only_against_the_grain_over_the_critical_chip() -> None:
    against = dataclasses.replace(CFG, grain="against")
    assert tear_depth(CFG, 60e-6) == 0.0
    assert tear_depth(against, 20e-6) == 0.0  # below h_tear
    assert tear_depth(against, 45e-6) == pytest.approx(20 * 20e-6 * math.tan(math.radians(5)))
    steep = dataclasses.replace(against, grain_slope=math.radians(10))
    assert tear_depth(steep, 45e-6) > tear_depth(against, 45e-6)


def _pull(
    process: PlanerProcess, normal: float, centroid: float, x: float = MOUTH_X, v: float = -0.1
):
    return process.step(_origin(x), X_AXIS, v, normal, centroid, 0.002)


def test_seated_sole_shaves_the_protrusion_and_resists_the_pull() -> None:
    p = PlanerProcess()
    out = _pull(p, 30.0, -0.055)
    assert out.regime == PlanerRegime.SHAVING
    assert CFG.protrusion < out.chip < CFG.protrusion + 10e-6  # sinks a few um
    friction = CFG.friction * 30.0 * math.tanh(0.1 / CFG.friction_velocity)
    assert out.resistance == pytest.approx(friction + cutting_forces(CFG, out.chip).cutting)
    assert out.resistance > 0  # against the pull (-x): the wood pushes the tool to +x


def test_extremes_skip_dig_stall_and_leave_the_board() -> None:
    p = PlanerProcess()
    # too little press at the head: the resultant near the tail lifts the mouth
    assert _pull(p, 5.0, -0.185).regime == PlanerRegime.SKIPPING
    # a heavy press concentrated at the mouth presses the sole into the surface
    dig = _pull(p, 120.0, 0.04)
    assert dig.regime == PlanerRegime.DIGGING and dig.chip >= CFG.dig_chip
    # a tool at rest or pushed does not cut; no normal force or a mouth off the board: no contact
    assert _pull(p, 30.0, -0.055, v=0.0).regime == PlanerRegime.STALLED
    assert _pull(p, 30.0, -0.055, v=0.1).regime == PlanerRegime.STALLED
    assert _pull(p, 0.0, -0.055).regime == PlanerRegime.NO_CONTACT
    off = _pull(p, 30.0, -0.12, x=0.55)
    assert off.regime == PlanerRegime.NO_CONTACT and off.chip == 0.0 and off.resistance > 0
    regimes = p.trace().regime
    assert regimes.tolist() == [2, 4, 1, 1, 0, 0]


def test_against_the_grain_a_thick_chip_tears_the_surface() -> None:
    p = PlanerProcess(dataclasses.replace(CFG, grain="against"))
    _pull(p, 30.0, -0.055, x=0.399)
    out = _pull(p, 30.0, -0.055, x=0.396)  # passes the centre of a bin (0.3975): it is cut
    assert out.regime == PlanerRegime.TEAR_OUT and out.tear > 0
    assert p.profile.max() == pytest.approx(out.chip + out.tear)
    assert np.count_nonzero(p.profile) == 1


def test_a_pull_leaves_a_planed_surface_and_a_summary() -> None:
    p = PlanerProcess()
    xs = np.arange(0.40, 0.30, -0.0002)  # 10 cm at 0.1 m/s, 2 ms ticks
    for x in xs:
        _pull(p, 30.0, -0.055, x=float(x))
    planed = (p.bin_x > 0.305) & (p.bin_x < 0.395)
    untouched = (p.bin_x < 0.29) | (p.bin_x > 0.41)
    assert np.all(p.profile[planed] > CFG.protrusion)
    assert np.all(p.profile[untouched] == 0.0)
    np.testing.assert_allclose(p.surface, CFG.board_top - p.profile)
    assert p.removed_volume == pytest.approx(0.012 * p.bin_width * p.profile.sum())
    s = p.summary()
    assert s.shaving_length == pytest.approx(0.1, rel=0.01)
    assert s.longest_shaving == pytest.approx(s.shaving_length)
    assert s.skip_share == 0.0 and not s.dug_in
    assert s.mean_thickness == pytest.approx(p.trace().chip.mean())
    # the sole rides on the highest surface: a second pull over the hollow just made skims it
    p.trace_start()
    for x in xs:
        _pull(p, 30.0, -0.055, x=float(x))
    assert summarize(p.trace()).shaving_length < 0.1 * s.shaving_length
    # an evenly planed edge gives the protrusion again
    p.profile[:] = 30e-6
    p.trace_start()
    for x in xs:
        _pull(p, 30.0, -0.055, x=float(x))
    assert summarize(p.trace()).mean_thickness == pytest.approx(s.mean_thickness, rel=0.02)
    assert np.all(p.profile[planed] > 30e-6 + CFG.protrusion)
    p.reset()
    assert p.profile.sum() == 0.0 and p.ticks == 0


# ------------------------------------------------------------------ MuJoCo
def test_binding_checks_the_scene() -> None:
    with pytest.raises(PlanerError, match=r"no geom 'dai'.*valid geoms"):
        PlanerProcess().bind(humanoid.load_model("workbench"))
    model = humanoid.load_model("planer")
    with pytest.raises(PlanerError, match="does not match PlanerConfig"):
        PlanerProcess(PlanerConfig(board_center=(0.3, 0.0, 0.7725))).bind(model)
    with pytest.raises(PlanerError, match="needs a ToolSim"):
        PlanerProcess().attach(object())


def test_the_tick_callback_feels_the_hands_and_its_forces_reach_the_wrists() -> None:
    sim = ToolSim(SimConfig(scene="planer"), plan=stand_plan(humanoid.load_model("planer")))
    kanna = PlanerProcess()
    kanna.attach(sim)
    assert sim.model.geom_condim[sim.model.geom("board").id] == 1  # friction is the model's
    sim.reset(seed=0)
    kanna.trace_start()
    sim.set_target_forces(np.array([[0.0, 8.0], [0.0, 16.0]]))
    for _ in range(25):
        obs = sim.step_frame()
    trace = kanna.trace()
    assert len(trace.regime) == 250 and not obs.fallen
    late = slice(150, None)
    assert trace.normal_force[late].mean() == pytest.approx(24.0, rel=0.2)  # 8 + 16 N
    # the resultant lies between the grips (right -0.18, left +0.02 from the mouth)
    assert -0.18 < trace.centroid[late].mean() < 0.02
    assert PlanerRegime.SHAVING not in trace.regime  # the tool rests (settling jiggles skip)
    assert kanna.profile.sum() == 0.0
