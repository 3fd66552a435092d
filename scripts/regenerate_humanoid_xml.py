"""Regenerate the humanoid's ``stand`` keyframes and tool grip frames in the model XML files.

Development tool (not used by the package at run time): solves the ``stand`` posture by
full-body IK with mink, writes the hands' grasp orientations into the tool's grip sites of
``scene_workbench.xml``, lets the robot settle under its position servos and stores the settled
``qpos`` (and the commanded angles as ``ctrl``) as keyframe ``stand`` of ``scene_workbench.xml``
and ``scene_humanoid.xml``; ``scene_planer.xml`` (the kanna, gripped at the same places) gets the
same grip frames and keyframe. See docs/robot.md ("Keyframe stand").

Usage::

    python scripts/regenerate_humanoid_xml.py              # rewrite src/latr/robot/model/*.xml
    python scripts/regenerate_humanoid_xml.py --out DIR    # copy the model files to DIR and
                                                           # regenerate there (to compare)
    diff -r DIR src/latr/robot/model
"""

from __future__ import annotations

import argparse
import re
import shutil
from pathlib import Path

import mink
import mujoco
import numpy as np

from latr.robot.humanoid import (
    MODEL_DIR,
    SCENES,
    TOOL_BODY,
    TOOL_GRIPS,
    actuator_ids,
    qpos_indices,
)

STAND_WAIST_HEIGHT = 0.60
"""Waist height of the ``stand`` posture [m] (knees slightly bent, lower than HRP-2's 0.649 m
half-sitting so that the hands reach the 0.8 m high bar)."""
STAND_FOOT_Y = 0.08
"""Lateral position of each sole centre in ``stand`` [m] (hips at +-0.06 m)."""


def solve_stand_pose(model: mujoco.MjModel, n_iter: int = 600) -> np.ndarray:
    """Solve the ``stand`` posture by full-body IK (mink): feet flat, hands on the tool grips.

    Tasks: both soles flat on the floor at ``y = +-STAND_FOOT_Y``, waist upright at
    :data:`STAND_WAIST_HEIGHT`, the robot's centre of mass over the middle of the feet, each hand
    grasp site at its tool grip site (tool at its scene pose, blade resting on the bar), and a
    posture regulariser towards HRP-2's half-sitting angles. Used to (re)generate the keyframe.

    Args:
        model: the ``workbench`` scene.
        n_iter: IK iterations.

    Returns:
        ``qpos`` ``[nq]`` of the posture (the tool at its scene pose).
    """
    data = mujoco.MjData(model)
    q0 = model.qpos0.copy()
    half_sit = {
        "hip_pitch": -0.45,
        "knee": 0.9,
        "ankle_pitch": -0.45,
        "elbow": -1.3,
        "shoulder_pitch": -0.5,
    }
    for side in "rl":
        for k, v in half_sit.items():
            q0[model.jnt_qposadr[model.joint(f"{side}_{k}").id]] = v
    q0[2] = STAND_WAIST_HEIGHT
    cfg = mink.Configuration(model, q0)
    mujoco.mj_forward(model, data)
    tool_adr = model.jnt_qposadr[model.joint(TOOL_BODY).id]
    tool_q = q0[tool_adr : tool_adr + 7].copy()

    tasks: list = []
    for foot, y in (("rfoot_sole", -STAND_FOOT_Y), ("lfoot_sole", STAND_FOOT_Y)):
        t = mink.FrameTask(foot, "site", position_cost=10.0, orientation_cost=10.0)
        t.set_target(
            mink.SE3.from_rotation_and_translation(mink.SO3.identity(), np.array([0.015, y, 0.0]))
        )
        tasks.append(t)
    waist = mink.FrameTask("waist", "body", position_cost=[0, 0, 5.0], orientation_cost=5.0)
    waist.set_target(
        mink.SE3.from_rotation_and_translation(
            mink.SO3.identity(), np.array([0.0, 0.0, STAND_WAIST_HEIGHT])
        )
    )
    tasks.append(waist)
    com = mink.ComTask(cost=[5.0, 5.0, 0.0])
    com.set_target(np.array([0.035, 0.0, 0.0]))
    tasks.append(com)
    # Hand grasp positions only: the grasp orientations are whatever the posture gives, and are
    # then written into the tool's grip sites (write_stand_keyframe).
    data.qpos[:] = q0
    mujoco.mj_forward(model, data)
    for hand, grip in TOOL_GRIPS.items():
        t = mink.FrameTask(hand, "site", position_cost=10.0, orientation_cost=0.0)
        rot = mink.SO3.identity()
        t.set_target(mink.SE3.from_rotation_and_translation(rot, data.site(grip).xpos.copy()))
        tasks.append(t)
    posture = mink.PostureTask(model, cost=0.01)
    posture.set_target(q0)
    tasks.append(posture)
    # Keep 10 deg away from the joint limits, so that the controller has room to move.
    limits = [mink.ConfigurationLimit(model, min_distance_from_limits=np.radians(10.0))]
    for _ in range(n_iter):
        vel = mink.solve_ik(cfg, tasks, 0.02, "daqp", damping=1e-3, limits=limits)
        cfg.integrate_inplace(vel, 0.02)
        cfg.q[tool_adr : tool_adr + 7] = tool_q
        cfg.update()
    return cfg.q.copy()


def _format(values: np.ndarray) -> str:
    return " ".join(f"{v:.6g}" for v in values)


def _load(model_dir: Path, scene: str) -> mujoco.MjModel:
    """Load scene ``scene`` (a key of :data:`latr.robot.humanoid.SCENES`) from ``model_dir``."""
    return mujoco.MjModel.from_xml_path(str(model_dir / SCENES[scene]))


def write_stand_keyframe(model_dir: Path = MODEL_DIR, settle_s: float = 2.0) -> None:
    """Regenerate the ``stand`` keyframes and the tool grip frames in the scene files.

    Solves :func:`solve_stand_pose`, stores the hands' grasp orientations in the tool's grip
    sites (so that the weld constraints hold in that posture), lets the robot settle under its
    position servos for ``settle_s`` seconds and writes the settled ``qpos`` (and the commanded
    joint angles as ``ctrl``) as keyframe ``stand`` of both scenes.

    Args:
        model_dir: folder holding the model files (rewritten in place).
        settle_s: settling time under the servos [s].
    """
    path = model_dir / SCENES["workbench"]
    model = _load(model_dir, "workbench")
    q = solve_stand_pose(model)
    data = mujoco.MjData(model)
    data.qpos[:] = q
    mujoco.mj_forward(model, data)
    text = path.read_text()
    tool_rot = data.body(TOOL_BODY).xmat.reshape(3, 3)
    for hand, grip in TOOL_GRIPS.items():
        rel = tool_rot.T @ data.site(hand).xmat.reshape(3, 3)
        quat = np.zeros(4)
        mujoco.mju_mat2Quat(quat, rel.reshape(-1))
        pattern = rf'(<site name="{grip}" pos="[^"]*")( quat="[^"]*")?'
        text = re.sub(pattern, rf'\1 quat="{_format(quat)}"', text)
    path.write_text(text)
    model = _load(model_dir, "workbench")
    data = mujoco.MjData(model)
    data.qpos[:] = q
    ctrl = q[qpos_indices(model)]
    data.ctrl[actuator_ids(model)] = ctrl
    mujoco.mj_forward(model, data)
    for _ in range(round(settle_s / model.opt.timestep)):
        mujoco.mj_step(model, data)
    key = (
        f'  <keyframe>\n    <key name="stand" qpos="{_format(data.qpos)}"\n'
        f'         ctrl="{_format(data.ctrl)}"/>\n  </keyframe>\n'
    )
    text = re.sub(r"  <keyframe>.*?</keyframe>\n", "", path.read_text(), flags=re.S)
    path.write_text(text.replace("</mujoco>", key + "</mujoco>"))
    # The robot alone: same joint angles, no tool.
    hpath = model_dir / SCENES["humanoid"]
    hmodel = _load(model_dir, "humanoid")
    hq = hmodel.qpos0.copy()
    hq[:7] = data.qpos[:7]
    hq[qpos_indices(hmodel)] = data.qpos[qpos_indices(model)]
    hkey = (
        f'  <keyframe>\n    <key name="stand" qpos="{_format(hq)}"\n'
        f'         ctrl="{_format(data.ctrl)}"/>\n  </keyframe>\n'
    )
    htext = re.sub(r"  <keyframe>.*?</keyframe>\n", "", hpath.read_text(), flags=re.S)
    hpath.write_text(htext.replace("</mujoco>", hkey + "</mujoco>"))
    sync_planer_scene(model_dir)


def sync_planer_scene(model_dir: Path = MODEL_DIR) -> None:
    """Copy the tool grip frames and keyframe ``stand`` of the workbench scene to the planer's.

    The kanna's grip sites sit where the hacksaw's do in the tool frame and its tool body starts
    at the same pose, so the workbench's posture holds the kanna too (the kanna's motion
    levels the sole on the board itself, :func:`latr.envs.tools.kanna.stroke_plan`).
    """
    work = (model_dir / SCENES["workbench"]).read_text()
    path = model_dir / SCENES["planer"]
    text = path.read_text()
    for grip in TOOL_GRIPS.values():
        site = re.search(rf'<site name="{grip}"[^>]*/>', work)
        if site is None:
            raise ValueError(f"no site {grip!r} in {SCENES['workbench']}")
        text = re.sub(rf'<site name="{grip}"[^>]*/>', site.group(0), text)
    key = re.search(r"  <keyframe>.*?</keyframe>\n", work, flags=re.S)
    if key is None:
        raise ValueError(f"no keyframe in {SCENES['workbench']}")
    text = re.sub(r"  <keyframe>.*?</keyframe>\n", "", text, flags=re.S)
    path.write_text(text.replace("</mujoco>", key.group(0) + "</mujoco>"))
    _load(model_dir, "planer")  # still compiles


def main(argv: list[str] | None = None) -> None:
    """Command line: regenerate in place, or in a copy of the model files (``--out``)."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--out",
        type=Path,
        default=None,
        help="copy the model files into this folder and regenerate them there "
        "(default: rewrite the package's model files in place)",
    )
    parser.add_argument("--settle", type=float, default=2.0, help="settling time [s]")
    args = parser.parse_args(argv)
    model_dir = MODEL_DIR
    if args.out is not None:
        args.out.mkdir(parents=True, exist_ok=True)
        for xml in sorted(MODEL_DIR.glob("*.xml")):
            shutil.copyfile(xml, args.out / xml.name)
        model_dir = args.out
    write_stand_keyframe(model_dir, args.settle)
    print(f"regenerated {', '.join(SCENES.values())} in {model_dir}")


if __name__ == "__main__":
    main()
