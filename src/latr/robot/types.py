"""Data shared by the robot's offline motion generation and its real-time controller.

Names in the humanoid model that the rest of the project relies on (the model file must keep them):

- free joint of the base body: ``root``
- hand grasp frames (sites): ``rhand_tool``, ``lhand_tool``
- sole frames (sites, at the sole's centre, z up): ``rfoot_sole``, ``lfoot_sole``
- wrist 6-axis force/torque sensors: ``rwrist_force``, ``rwrist_torque``, ``lwrist_force``,
  ``lwrist_torque``; ankle sensors: ``rankle_force``, ``rankle_torque``, ``lankle_force``,
  ``lankle_torque``
- one position actuator per actuated joint, named like its joint, ``ctrlrange`` = joint range,
  ``forcerange`` = the motor's torque limit.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

HANDS = ("rhand_tool", "lhand_tool")
FEET = ("rfoot_sole", "lfoot_sole")


class MotionPlan(NamedTuple):
    """An offline-generated motion (paper II-A): what the real-time controller plays back.

    Attributes:
        dt: time between two samples of the plan [s].
        qpos: joint trajectory theta_i of the whole robot, MuJoCo ``qpos`` layout, ``[N, nq]``.
        tool_pose: tool pose sequence P_i^tool as position and quaternion (w, x, y, z),
            ``[N, 7]`` in the world frame [m].
        hand_pos: planned position of each hand's grasp site, ``[N, 2, 3]`` (right, left) [m].
        f_def: heuristic target contact reaction force per hand F_i^def, ``[N, 2, 3]`` in the
            world frame [N].
    """

    dt: float
    qpos: np.ndarray
    tool_pose: np.ndarray
    hand_pos: np.ndarray
    f_def: np.ndarray
