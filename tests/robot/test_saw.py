"""The hacksaw process model: chip, friction, skating, binding, stick-slip, kerf, ToolSim hook."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from latr.robot.processes import saw as sawmod
from latr.robot.processes.saw import (
    FrictionState,
    SawConfig,
    SawError,
    SawProcess,
    SawRegime,
    SawTrace,
    cut_forces,
    friction_coefficient,
    friction_step,
    linear_loads,
    regime_of,
    saw_forces,
    winkler_loads,
)

CFG = SawConfig()


def _regime(normal: float, velocity: float = 0.1, **kw: float) -> tuple[sawmod.CutForces, int]:
    cut = saw_forces(CFG, velocity, normal, **kw)
    return cut, int(regime_of(CFG, cut, stuck=False))


# ------------------------------------------------------------------ config and errors
def test_config_values_and_derived_quantities() -> None:
    assert CFG.tooth_pitch == pytest.approx(1.058e-3, abs=1e-6)  # 24 TPI
    assert CFG.bite_load == pytest.approx(5e6 * 0.9e-3 * 25e-6)  # sigma_perp b r_e = 0.11 N
    assert 3e4 < CFG.blade_stiffness < 4e4  # 48 E I / l^3 of a 12.5 x 0.63 x 300 mm blade
    assert CFG.cut_length == pytest.approx(0.045)
    assert CFG.gullet_chip(CFG.cut_length) == pytest.approx(26e-6, rel=0.02)


def test_every_config_field_has_a_docstring(fields_documented) -> None:
    fields_documented(SawConfig)


@pytest.mark.parametrize(
    ("change", "words"),
    [
        ({"kinetic_friction": 0.6}, "static_friction"),
        ({"tooth_pitch": -1.0}, "tooth_pitch"),
        ({"kerf_width": 0.5e-3}, "blade_thickness"),
        ({"pull_efficiency": 1.5}, "[0, 1]"),
        ({"profile_bins": 1}, "profile_bins"),
    ],
)
def test_bad_config_raises_naming_the_constraint(change: dict, words: str) -> None:
    with pytest.raises(SawError, match=words.replace("[", r"\[").replace("]", r"\]")):
        SawConfig(**change)


def test_bad_arguments_name_the_valid_options() -> None:
    with pytest.raises(SawError, match=r"\+1 \(push\) or -1 \(pull\)"):
        cut_forces(CFG, 0, np.ones(4), np.ones(4))
    with pytest.raises(SawError, match=r"\[0, 1\]"):
        linear_loads(10.0, 4, unevenness=2.0)


# ------------------------------------------------------------------ load sharing
def test_winkler_loads_share_the_force_and_lift_off() -> None:
    even = winkler_loads(np.zeros(8), 16.0, 1000.0)
    np.testing.assert_allclose(even, 2.0)
    # a blade pitched by 1 mm over the cut under a light load touches at its low end only
    gaps = np.linspace(0.0, 1e-3, 8)
    q = winkler_loads(gaps, 1.0, 1000.0)
    assert q.sum() == pytest.approx(1.0)
    assert q[0] > 0 and q[-1] == 0.0
    assert np.all(np.diff(q) <= 0)
    assert winkler_loads(gaps, 0.0, 1000.0).sum() == 0.0


# ------------------------------------------------------------------ the extremes
def test_no_press_is_no_contact_and_light_press_skates_with_friction_only() -> None:
    cut, regime = _regime(0.0)
    assert regime == SawRegime.NO_CONTACT
    assert cut.cutting_force == 0.0
    cut, regime = _regime(3.0)  # 0.07 N per tooth < f_0 = 0.11 N: no tooth bites
    assert regime == SawRegime.SKATING
    assert cut.chip_mean == 0.0 and cut.cutting_force == 0.0 and cut.biting_fraction == 0.0
    assert cut.friction_load == pytest.approx(3.0)  # friction on the normal force only
    fric, cutting, _ = friction_step(CFG, FrictionState(), 0.1, cut.friction_load, 0.0, 0.002)
    assert cutting == 0.0
    assert fric == pytest.approx(-CFG.kinetic_friction * 3.0, rel=1e-3)


def test_moderate_push_gives_a_chip_of_tens_of_micrometres() -> None:
    for normal in (20.0, 30.0):
        cut, regime = _regime(normal)
        assert regime == SawRegime.CUTTING
        assert 8e-6 < cut.chip_mean < 30e-6  # 12 and 18 um
        assert cut.biting_fraction == 1.0
        assert cut.cutting_force > CFG.kinetic_friction * cut.friction_load  # cutting dominates
        assert cut.side_force < 0.2 * normal


def test_pull_stroke_cuts_much_less_than_push() -> None:
    push, _ = _regime(20.0, velocity=0.1)
    pull, regime = _regime(20.0, velocity=-0.1)
    assert pull.chip_mean < 0.15 * push.chip_mean
    assert pull.cutting_force < 0.15 * push.cutting_force
    assert pull.friction_load == pytest.approx(push.friction_load, rel=0.1)  # it still rubs
    assert regime in (SawRegime.SKATING, SawRegime.CUTTING)


def test_very_hard_press_binds_with_little_extra_chip_per_newton() -> None:
    moderate, _ = _regime(30.0)
    hard, regime = _regime(100.0)
    assert regime == SawRegime.BINDING
    assert hard.clog > 1.0  # the gullets overflow
    # chip per newton of press falls to less than half; 60 -> 100 N adds almost nothing
    assert hard.chip_mean / 100.0 < 0.5 * moderate.chip_mean / 30.0
    assert saw_forces(CFG, 0.1, 100.0).chip_mean < 1.1 * saw_forces(CFG, 0.1, 60.0).chip_mean
    # the packed sawdust presses on the walls: friction grows faster than the press
    assert hard.side_force > 0.5 * 100.0
    assert hard.friction_load / 100.0 > 1.3 * moderate.friction_load / 30.0


def test_uneven_press_binds_earlier_and_cuts_less() -> None:
    even, even_regime = _regime(30.0)
    uneven, uneven_regime = _regime(30.0, unevenness=1.0)
    assert even_regime == SawRegime.CUTTING
    assert uneven_regime == SawRegime.BINDING
    assert uneven.chip_mean < even.chip_mean
    assert uneven.side_force > 1.5 * even.side_force


def test_a_twisted_blade_binds_once_the_kerf_has_walls() -> None:
    shallow, _ = _regime(20.0, depth=0.0, tilt=0.05)
    deep, regime = _regime(20.0, depth=0.02, tilt=0.05)  # 0.05 rad over 12.5 mm > 0.27 mm
    assert shallow.side_force == pytest.approx(saw_forces(CFG, 0.1, 20.0).side_force)
    assert regime == SawRegime.BINDING
    assert deep.side_force > 10.0


# ------------------------------------------------------------------ friction, stick-slip
def test_stribeck_friction_and_break_away() -> None:
    assert friction_coefficient(CFG, 0.0) == pytest.approx(CFG.static_friction)
    assert friction_coefficient(CFG, 0.2) == pytest.approx(CFG.kinetic_friction)
    # stuck: the teeth hold a small drive, and break away beyond mu_s N + F_c
    state = FrictionState(stuck=True)
    hold, cut, state = friction_step(CFG, state, 1e-3, 20.0, 5.0, 0.002)
    assert state.stuck and cut == 0.0 and hold < 0
    state = FrictionState(stuck=True, presliding=(0.5 * 20.0 + 5.0) / CFG.stick_stiffness)
    fric, cut, state = friction_step(CFG, state, 1e-3, 20.0, 5.0, 0.002)
    assert not state.stuck and cut == -5.0 and fric < 0


def _drive(normal: float, unevenness: float = 0.0) -> tuple[int, float, float]:
    """Blade (3 kg with the hands) pulled at 0.1 m/s through a stiff arm (10 kN/m), 1 s.

    Returns (stick episodes, velocity std / mean, stuck fraction) over the second half.
    """
    dt, mass, k, c, speed = 0.002, 3.0, 1e4, 20.0, 0.1
    state, x, v, xd = FrictionState(), 0.0, 0.0, 0.0
    vel, stuck = [], []
    for _ in range(500):
        xd += speed * dt
        drive = state.presliding if state.stuck else v
        cut = saw_forces(CFG, 1.0 if drive >= 0 else -1.0, normal, 0.005, unevenness)
        fric, fc, state = friction_step(CFG, state, v, cut.friction_load, cut.cutting_force, dt)
        v += (k * (xd - x) + c * (speed - v) + fric + fc) / mass * dt
        x += v * dt
        vel.append(v)
        stuck.append(state.stuck)
    s = np.array(stuck[250:], dtype=int)
    w = np.array(vel[250:])
    return int(np.sum(np.diff(s) == 1)), float(w.std() / speed), float(s.mean())


def test_hard_press_sticks_and_slips_moderate_press_slides() -> None:
    episodes, cv, stuck = _drive(20.0)
    assert episodes == 0 and stuck == 0.0 and cv < 0.2
    episodes, cv, stuck = _drive(100.0)
    assert episodes >= 2 and stuck > 0.2 and cv > 0.5


# ------------------------------------------------------------------ the kerf
def _strokes(
    process: SawProcess, normal: float, n_strokes: int, stroke: float = 0.08, period: float = 1.6
) -> list[float]:
    """Prescribed sinusoidal strokes of a level blade; depth after each push and each pull."""
    dt = 0.002
    n = round(period / dt)
    depths = []
    axis = np.array([1.0, 0.0, 0.0])
    for _ in range(n_strokes):
        for i in range(n):
            t = i * dt
            x = 0.40 + 0.5 * stroke * (1 - np.cos(2 * np.pi * t / period))
            v = 0.5 * stroke * 2 * np.pi / period * np.sin(2 * np.pi * t / period)
            origin = np.array([x, 0.0, CFG.block_top - process.depth])
            process.step(origin, axis, v, normal, dt)
            if i in (n // 2 - 1, n - 1):
                depths.append(process.depth)
    return depths


def test_the_kerf_deepens_over_strokes_monotonically_and_mostly_on_the_push() -> None:
    process = SawProcess()
    depths = _strokes(process, 20.0, n_strokes=3)
    trace = process.trace()
    push_gain = np.diff([0.0, *depths])[0::2]
    pull_gain = np.diff([0.0, *depths])[1::2]
    assert np.all(np.diff(depths) >= 0)
    # 12 um per tooth x (80 mm / 1.06 mm) teeth passing = 0.9 mm per push stroke, less the
    # stick phases at the stroke ends
    assert np.all((push_gain > 0.5e-3) & (push_gain < 1.0e-3))
    assert np.all(pull_gain < 0.15 * push_gain)
    # removed volume = depth x kerf width x cut length
    assert process.removed_volume == pytest.approx(
        process.depth * CFG.kerf_width * CFG.cut_length, rel=1e-9
    )
    assert process.removed_volume > 0
    # the trace: one sample per tick, chip only when not stuck
    assert isinstance(trace, SawTrace)
    assert trace.velocity.shape == (3 * 800,) and trace.dt == 0.002
    assert trace.tooth_pitch == CFG.tooth_pitch
    assert np.all(trace.chip[trace.stuck] == 0.0)
    assert trace.stuck.any() and not trace.stuck.all()  # stuck at the stroke reversals
    assert 8e-6 < np.median(trace.chip[trace.velocity > 0.05]) < 30e-6
    assert set(process.regimes().tolist()) <= {int(r) for r in SawRegime}


def test_no_press_removes_nothing_and_reset_keeps_or_clears_the_kerf() -> None:
    process = SawProcess()
    _strokes(process, 2.0, n_strokes=1)
    assert process.depth == 0.0
    assert (process.regimes() == SawRegime.SKATING).mean() > 0.5
    _strokes(process, 20.0, n_strokes=1)
    depth = process.depth
    process.reset(keep_kerf=True)
    assert process.depth == depth and process.trace().velocity.size == 0
    process.reset(keep_kerf=False)
    assert process.depth == 0.0 and process.removed_volume == 0.0


def test_a_bin_cut_through_removes_no_more_wood() -> None:
    process = SawProcess()
    height = CFG.block_height
    process.profile[:8] = height  # the first half of the cut is through
    origin = np.array([0.40, 0.0, CFG.block_top - process.depth])
    for _ in range(200):
        step = process.step(origin, np.array([1.0, 0.0, 0.0]), 0.1, 20.0, 0.002)
    assert np.all(process.profile[:8] == height)
    assert np.all(step.cut.chip[:8] == 0.0) and np.all(step.cut.chip[8:] > 0.0)
    assert not process.cut_through
    process.profile[:] = height
    assert process.cut_through
    assert process.step(origin, np.array([1.0, 0.0, 0.0]), 0.1, 20.0, 0.002).cut.chip_mean == 0


def test_saw_trace_has_the_agreed_fields() -> None:
    assert SawTrace._fields == (
        "dt",
        "velocity",
        "normal_force",
        "chip",
        "friction_force",
        "cutting_force",
        "stuck",
        "tooth_pitch",
    )


# ------------------------------------------------------------------ MuJoCo
def test_binding_to_a_scene_checks_names_and_the_block() -> None:
    from latr.robot import humanoid

    model = humanoid.load_model("workbench")
    with pytest.raises(SawError, match=r"no geom 'oak'.*'wood'"):
        SawProcess(SawConfig(wood_geom="oak")).bind(model)
    with pytest.raises(SawError, match="does not match"):
        SawProcess(SawConfig(block_center=(0.5, 0.0, 0.7725))).bind(model)
    process = SawProcess()
    process.bind(model)
    wood = model.geom("wood").id
    assert model.geom_condim[wood] == 1  # frictionless: friction is the process model's
    assert model.geom_priority[wood] > model.geom_priority[model.geom("blade").id]
    process.profile[:] = 0.004
    process.reset(keep_kerf=True)
    assert model.geom_margin[wood] == pytest.approx(-0.004)  # contact at the kerf bottom


def test_toolsim_stroke_with_the_saw_cuts_and_the_wrists_feel_it() -> None:
    from latr.robot.sim import ToolSim

    sim = ToolSim()
    process = SawProcess()
    process.attach(sim)
    process.reset(keep_kerf=False)
    obs = sim.reset(seed=0)
    press, amplitude = 10.0, 20.0  # N per hand: a push stroke driven by the push target
    hand_x, model_force, regimes = [], [], []
    for k in range(36):
        push = -amplitude * min(k / 15.0, 1.0)  # reaction target: ramp the push up in 0.3 s
        sim.set_target_forces(np.array([[push, press], [push, press]]))
        process.trace_start()
        obs = sim.step_frame()
        tr = process.trace()
        hand_x.append(obs.hand_force[:, 0].sum())
        model_force.append(float(np.mean(tr.friction_force + tr.cutting_force)))
        regimes.append(process.regimes())
        assert not obs.fallen, sim.fall_reason
    assert process.depth > 2e-5  # it cut
    assert sim.model.geom_margin[sim.model.geom("wood").id] == pytest.approx(-process.depth)
    cutting = [i for i, r in enumerate(regimes) if np.all(r == SawRegime.CUTTING)]
    assert len(cutting) >= 3
    for i in cutting:
        # the wrists feel the model's tangential force (reaction against the push)
        assert hand_x[i] < 0
        assert abs(hand_x[i]) == pytest.approx(model_force[i], rel=0.15)
        assert model_force[i] > 15.0
    assert obs.cop_margin > 0.02
    assert np.isfinite(sim.data.qpos).all()
    assert mujoco.mj_name2id(sim.model, mujoco.mjtObj.mjOBJ_GEOM, "wood") >= 0


def test_a_deep_kerf_lowers_the_wood_geom_beyond_the_margins_reach() -> None:
    from latr.robot import humanoid

    model = humanoid.load_model("workbench")
    process = SawProcess()
    process.bind(model)
    wood = model.geom("wood").id
    pos0 = model.geom_pos[wood].copy()
    process.profile[:] = 0.025  # deeper than MARGIN_DEPTH
    process.reset(keep_kerf=True)
    assert model.geom_margin[wood] == pytest.approx(-sawmod.MARGIN_DEPTH)
    assert model.geom_pos[wood][2] == pytest.approx(pos0[2] - (0.025 - sawmod.MARGIN_DEPTH))
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)  # the geom really moved (not placed at its body)
    assert data.geom_xpos[wood][2] == pytest.approx(0.7725 - 0.015)
    process.reset()  # a fresh cut puts it back
    assert model.geom_margin[wood] == pytest.approx(0.0) and np.allclose(model.geom_pos[wood], pos0)


def test_fit_scene_moves_and_resizes_the_wood_geom() -> None:
    from latr.robot import humanoid

    model = humanoid.load_model("workbench")
    config = SawConfig(
        block_center=(0.41, 0.01, 0.78), block_half_size=(0.0212, 0.15, 0.015), fit_scene=True
    )
    SawProcess(config).bind(model)  # checks the box: it fits now
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    wood = model.geom("wood").id
    np.testing.assert_allclose(data.geom_xpos[wood], (0.41, 0.01, 0.78))
    np.testing.assert_allclose(model.geom_size[wood], (0.0212, 0.15, 0.015))
    assert model.geom_rbound[wood] == pytest.approx(np.linalg.norm((0.0212, 0.15, 0.015)))
