"""The HRP-2-like model: name contract, HRP-2 dimensions, limits, sensors, balance helpers."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from latr.robot import humanoid
from latr.robot.types import FEET, HANDS


@pytest.fixture(scope="module")
def model() -> mujoco.MjModel:
    return humanoid.load_model("workbench")


def _stand(model: mujoco.MjModel, steps: int = 0) -> mujoco.MjData:
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("stand").id)
    mujoco.mj_forward(model, data)
    for _ in range(steps):
        mujoco.mj_step(model, data)
    return data


def test_name_contract(model: mujoco.MjModel) -> None:
    assert model.joint("root").type == mujoco.mjtJoint.mjJNT_FREE
    for site in (*HANDS, *FEET, "tool_grip_r", "tool_grip_l", "tool_tip", "tool_edge"):
        assert mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, site) >= 0, site
    for s in ("rwrist", "lwrist", "rankle", "lankle"):
        assert model.sensor(f"{s}_force").type == mujoco.mjtSensor.mjSENS_FORCE
        assert model.sensor(f"{s}_torque").type == mujoco.mjtSensor.mjSENS_TORQUE
    for weld in humanoid.GRIP_WELDS:
        assert model.eq(weld).type == mujoco.mjtEq.mjEQ_WELD
    # one position actuator per actuated joint, named like it, ctrlrange = joint range
    assert model.nu == len(humanoid.JOINT_NAMES) == 30
    for name in humanoid.JOINT_NAMES:
        act = model.actuator(name)
        assert model.joint(int(act.trnid[0])).name == name
        np.testing.assert_allclose(act.ctrlrange, model.joint(name).range)
        assert act.forcerange[1] > 0 and act.forcerange[0] == -act.forcerange[1]
        assert act.biasprm[1] < 0  # position servo: bias -kp * q


def test_hrp2_dimensions(model: mujoco.MjModel) -> None:
    # HRP-2 published specifications (Kaneko et al., ICRA 2004): 58 kg, 1539 mm, 30 DOF
    assert humanoid.robot_mass(model) == pytest.approx(58.0, abs=0.01)
    counts = (
        len(humanoid.LEG_JOINTS),
        len(humanoid.CHEST_JOINTS),
        len(humanoid.HEAD_JOINTS),
        len(humanoid.ARM_JOINTS) + len(humanoid.GRIPPER_JOINTS),
    )
    assert counts == (12, 2, 2, 14)
    hm = humanoid.load_model("humanoid")
    data = mujoco.MjData(hm)  # qpos0: straight legs, waist at its body position
    data.qpos[2] = 0.705  # thigh 0.30 + shank 0.30 + ankle 0.105
    mujoco.mj_forward(hm, data)
    top = max(
        data.geom_xpos[g][2] + hm.geom_size[g][2]
        for g in range(hm.ngeom)
        if hm.geom_type[g] == mujoco.mjtGeom.mjGEOM_BOX
    )
    bottom = min(humanoid.sole_corners(hm, data, f)[:, 2].min() for f in FEET)
    assert bottom == pytest.approx(0.0, abs=1e-6)
    assert top - bottom == pytest.approx(1.539, abs=0.01)
    # links have physical inertias (no massless or point-mass bodies)
    robot = [b for b in range(1, hm.nbody)]
    assert np.all(hm.body_mass[robot] >= 0.1)
    assert np.all(hm.body_inertia[robot] > 1e-5)


def test_limits(model: mujoco.MjModel) -> None:
    lo, hi = humanoid.joint_limits(model)
    tau = humanoid.torque_limits(model)
    assert lo.shape == hi.shape == tau.shape == (30,)
    assert np.all(lo < hi)
    knee = humanoid.JOINT_NAMES.index("r_knee")
    assert np.degrees(hi[knee]) == pytest.approx(150.0)
    assert tau[knee] == pytest.approx(300.0)
    assert np.all(tau > 0)
    legs = [humanoid.JOINT_NAMES.index(n) for n in humanoid.LEG_JOINTS]
    arms = [humanoid.JOINT_NAMES.index(n) for n in humanoid.ARM_JOINTS]
    assert tau[legs].min() > tau[arms].max() / 2


def test_unknown_scene_lists_valid_names() -> None:
    with pytest.raises(ValueError, match=r"humanoid.*workbench"):
        humanoid.load_model("garage")


def test_stand_keyframe_feet_flat_hands_on_tool(model: mujoco.MjModel) -> None:
    data = _stand(model)
    for foot in FEET:
        assert abs(data.site(foot).xpos[2]) < 2e-3
        assert data.site(foot).xmat.reshape(3, 3)[2, 2] > np.cos(np.radians(1.0))
    for hand, grip in humanoid.TOOL_GRIPS.items():
        assert np.linalg.norm(data.site(hand).xpos - data.site(grip).xpos) < 2e-3
    _, polygon, margin = humanoid.balance_state(model, data)
    assert margin > 0.05
    com = humanoid.robot_com(model, data)
    assert humanoid.polygon_margin(com[:2], polygon) > 0.05
    # knees slightly bent
    knee = data.qpos[model.jnt_qposadr[model.joint("r_knee").id]]
    assert np.radians(20) < knee < np.radians(90)


def test_robot_stands_still_under_its_servos() -> None:
    model = humanoid.load_model("humanoid")
    data = _stand(model)
    base0 = data.qpos[:3].copy()
    for _ in range(round(10.0 / model.opt.timestep)):
        mujoco.mj_step(model, data)
    assert np.linalg.norm(data.qpos[:3] - base0) < 2e-3
    assert humanoid.base_tilt(model, data) < np.radians(1.0)
    assert np.abs(data.qvel).max() < 1e-3


def test_compensated_wrist_forces_sum_to_the_wood_reaction(model: mujoco.MjModel) -> None:
    data = _stand(model, steps=250)
    comp = np.stack([humanoid.compensated_wrist_wrench(model, data, h) for h in HANDS])
    raw = np.stack([humanoid.raw_wrist_wrench(model, data, h) for h in HANDS])
    # contact force of the wood (and bench) on the blade, world frame
    blade = model.geom("blade").id
    f6 = np.zeros(6)
    wood = np.zeros(3)
    for i in range(data.ncon):
        c = data.contact[i]
        if blade in (c.geom1, c.geom2):
            mujoco.mj_contactForce(model, data, i, f6)
            f = c.frame.reshape(3, 3).T @ f6[:3]  # on geom2, world
            wood += f if c.geom2 == blade else -f
    assert wood[2] > 1.0  # the blade rests on the bar
    np.testing.assert_allclose(comp[:, :3].sum(axis=0), wood, atol=0.3)
    # the raw readings (forearm on hand) also carry the hand and tool weight: 0.6 kg per hand
    # plus the 0.55 kg tool
    assert (raw[:, 2] + comp[:, 2]).sum() == pytest.approx((1.2 + 0.55) * 9.81, abs=1e-6)


def test_compensation_is_zero_for_a_free_hand() -> None:
    model = humanoid.load_model("humanoid")
    data = _stand(model, steps=200)
    for hand in HANDS:
        wrench = humanoid.compensated_wrist_wrench(model, data, hand, tool_share=0.0)
        assert np.abs(wrench).max() < 0.05


def test_convex_hull_and_margin_known_data() -> None:
    pts = np.array([[0, 0], [2, 0], [2, 1], [0, 1], [1, 0.5], [1, 0]], dtype=float)
    hull = humanoid.convex_hull_2d(pts)
    assert len(hull) == 4
    assert {tuple(p) for p in hull} == {(0, 0), (2, 0), (2, 1), (0, 1)}
    assert humanoid.polygon_margin(np.array([1.0, 0.5]), hull) == pytest.approx(0.5)
    assert humanoid.polygon_margin(np.array([1.8, 0.5]), hull) == pytest.approx(0.2)
    assert humanoid.polygon_margin(np.array([3.0, 0.5]), hull) == pytest.approx(-1.0)
    assert humanoid.polygon_margin(np.array([np.nan, 0.0]), hull) == -np.inf


def test_support_polygon_and_cop_under_a_pull(model: mujoco.MjModel) -> None:
    data = _stand(model)
    tool = model.body("tool").id
    for k in range(300):
        data.xfrc_applied[tool, 0] = -40.0 * min(k / 200, 1.0)
        mujoco.mj_step(model, data)
    polygon = humanoid.support_polygon(model, data)
    xs = polygon[:, 0]
    assert xs.max() - xs.min() == pytest.approx(0.24, abs=0.005)  # sole length
    cop = humanoid.center_of_pressure(model, data)
    assert cop[0] < 0.0  # pulled towards the heels
    via_ft = humanoid.BalanceMonitor(model, source="ankle_ft")(data)
    via_contacts = humanoid.BalanceMonitor(model, source="contacts")(data)
    np.testing.assert_allclose(via_ft[0], cop, atol=2e-4)
    np.testing.assert_allclose(via_contacts[0], cop, atol=1e-9)
    assert via_ft[2] == pytest.approx(humanoid.polygon_margin(cop, polygon), abs=2e-3)
