"""First-order motor temperature model and the ``latr robot thermal`` comparison."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from latr.cli import app
from latr.robot import thermal
from latr.robot.thermal import MOTOR_CLASSES, MotorClass, ThermalParams


def _params() -> ThermalParams:
    return ThermalParams.from_limits(np.array([300.0, 100.0, 30.0]), ("knee", "elbow", "wrist"))


def test_step_torque_approaches_steady_state_with_the_time_constant() -> None:
    """Hand-worked case: knee class, 30 N m held from ambient.

    i = 30 / 9.6 = 3.125 A, P = 1.2 * 3.125^2 = 11.72 W, T_ss - T_amb = 6.6 * 11.72 = 77.34 K,
    T(t) = 25 + 77.34 (1 - exp(-t / 1100 s)).
    """
    params = _params()
    dt, n = 5.0, 2000
    tau = np.zeros((n, 3))
    tau[:, 0] = 30.0
    temps = thermal.simulate_temperature(tau, dt, params)
    rise = 6.6 * 1.2 * (30.0 / 9.6) ** 2
    assert rise == pytest.approx(77.34375)
    t = (np.arange(n) + 1) * dt
    np.testing.assert_allclose(temps[:, 0], 25.0 + rise * (1.0 - np.exp(-t / 1100.0)), rtol=1e-12)
    k = round(1100.0 / dt) - 1  # t = tau_th: 63.2 % of the rise
    assert temps[k, 0] - 25.0 == pytest.approx(rise * (1.0 - np.exp(-1.0)), rel=1e-9)
    assert temps[-1, 0] == pytest.approx(25.0 + rise, rel=1e-3)  # ~9 time constants
    np.testing.assert_allclose(temps[:, 1:], 25.0)  # unloaded joints stay at ambient
    np.testing.assert_allclose(thermal.steady_state_temperature(tau[0], params)[0], 25.0 + rise)


def test_cooling_from_a_hot_start_is_exponential() -> None:
    params = _params()
    temps = thermal.simulate_temperature(
        np.zeros((600, 3)), 1.0, params, initial=np.array([80.0, 60.0, 40.0])
    )
    t = np.arange(1, 601)
    tau_th = np.array([1100.0, 1000.0, 600.0])
    expected = 25.0 + (np.array([55.0, 35.0, 15.0]) * np.exp(-t[:, None] / tau_th))
    np.testing.assert_allclose(temps, expected, rtol=1e-12)


def test_integration_is_exact_for_piecewise_constant_torque() -> None:
    """Zero-order hold is exact: halving dt (each sample repeated) gives the same temperatures."""
    rng = np.random.default_rng(0)
    params = _params()
    tau = rng.uniform(-200.0, 200.0, size=(50, 3)) * np.array([1.0, 0.3, 0.1])
    coarse = thermal.simulate_temperature(tau, 2.0, params)
    fine = thermal.simulate_temperature(np.repeat(tau, 2, axis=0), 1.0, params)
    np.testing.assert_allclose(coarse, fine[1::2], rtol=1e-12)
    # Heat does not depend on the torque's sign.
    np.testing.assert_allclose(thermal.simulate_temperature(-tau, 2.0, params), coarse)


def test_session_repeats_the_stroke() -> None:
    params = _params()
    stroke = np.array([[30.0, 10.0, 1.0], [10.0, 20.0, 2.0], [0.0, 0.0, 0.0]])
    temps = thermal.session_temperature(stroke, 0.5, 4, params)
    assert temps.shape == (12, 3)
    np.testing.assert_allclose(
        temps, thermal.simulate_temperature(np.tile(stroke, (4, 1)), 0.5, params)
    )
    assert np.all(np.diff(temps[2::3, 0]) > 0.0)  # heats up stroke after stroke


def test_motor_classes_and_validation() -> None:
    params = _params()
    assert [m.name for m in params.motors] == ["150W", "90W", "20W"]
    assert thermal.motor_class_for(150.0) is MOTOR_CLASSES["150W"]
    assert thermal.motor_class_for(149.0) is MOTOR_CLASSES["90W"]
    assert MOTOR_CLASSES["150W"].loss(9.6) == pytest.approx(1.2)
    assert MOTOR_CLASSES["150W"].heat_capacity == pytest.approx(1100.0 / 6.6)
    with pytest.raises(ValueError, match="resistance must be positive"):
        MotorClass("bad", 0.0, 1.0, 1.0, 1.0)
    with pytest.raises(ValueError, match="torques must be"):
        thermal.simulate_temperature(np.zeros((5, 2)), 0.1, params)
    with pytest.raises(ValueError, match="motors"):
        ThermalParams(tau_max=(1.0, 2.0), motors=(MOTOR_CLASSES["20W"],))
    with pytest.raises(ValueError, match="valid tools"):
        thermal.compare_session("chisel")


def test_thermal_command_prints_and_writes_the_comparison(tmp_path: Path) -> None:
    result = CliRunner().invoke(
        app,
        [
            "robot",
            "thermal",
            "--strokes",
            "60",
            "--samples",
            "8",
            "--dt",
            "0.5",
            "--out",
            str(tmp_path),
        ],
    )
    assert result.exit_code == 0, result.output
    assert "Peak motor temperature" in result.output and "r_knee" in result.output
    for name in ("thermal_saw.png", "thermal_saw.json", "thermal_saw.txt"):
        assert (tmp_path / name).stat().st_size > 0
    summary = json.loads((tmp_path / "thermal_saw.json").read_text())
    assert summary["session_s"] == pytest.approx(60 * 8 * 0.5)
    assert summary["load_cost"]["optimized"] < summary["load_cost"]["plain"]
    assert summary["hottest"]["optimized"][1] < summary["hottest"]["plain"][1]
    assert max(summary["hand_error_mm"].values()) < 3.0


def test_thermal_command_rejects_an_unknown_tool(tmp_path: Path) -> None:
    result = CliRunner().invoke(
        app, ["robot", "thermal", "--tool", "chisel", "--out", str(tmp_path)]
    )
    assert result.exit_code == 2
    assert "valid tools" in result.output


def test_heat_weights_follow_the_motors_heating() -> None:
    params = ThermalParams.from_limits(np.array([300.0, 220.0, 100.0, 30.0, 10.0]))
    w = thermal.heat_weights(params)
    assert np.sqrt(np.mean(w**2)) == pytest.approx(1.0)
    # w^2 proportional to R_th R (tau_max / k_tau)^2: same class scales with tau_max^2.
    assert (w[0] / w[1]) ** 2 == pytest.approx((300.0 / 220.0) ** 2)
    rise = [
        6.6 * 1.2 * (300 / 9.6) ** 2,
        7.8 * 0.8 * (100 / 5.0) ** 2,
        16.0 * 2.3 * (30 / 1.6) ** 2,
    ]
    assert (w[0] / w[2]) ** 2 == pytest.approx(rise[0] / rise[1])
    assert (w[0] / w[3]) ** 2 == pytest.approx(rise[0] / rise[2])
    with pytest.raises(ValueError, match="valid weights"):
        thermal.compare_session("saw", weights="torque")
