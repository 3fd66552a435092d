"""Concrete teachers (paper III-B, IV-A): each returns a Demonstration or None (teaching failed).

| teacher                | source of the teaching                                          |
|------------------------|-----------------------------------------------------------------|
| :class:`PolicyTeacher` | a trained policy acting in its own env (actions hidden)         |
| :class:`RecordedTeacher` | recorded state-only episodes replayed from an ``.npz`` file   |
| ``kinesthetic.KinestheticTeacher`` | the hacksaw, a simulated person pushing on the     |
|                        | forearms (paper IV-B-2); import it from                         |
|                        | :mod:`latr.teachers.kinesthetic` (it loads MuJoCo)              |
| ``web.WebTeacher``     | a person in the browser console (keys; a tool's forearm push);  |
|                        | import it from :mod:`latr.teachers.web` (it serves a web page)  |
"""

from latr.teachers.policy import PolicyTeacher, as_action_fn
from latr.teachers.recorded import (
    RecordedTeacher,
    default_pendulum_demos_path,
    default_pendulum_expert_path,
    default_pendulum_teacher,
    load_demonstrations,
    save_demonstrations,
)

__all__ = [
    "PolicyTeacher",
    "RecordedTeacher",
    "as_action_fn",
    "default_pendulum_demos_path",
    "default_pendulum_expert_path",
    "default_pendulum_teacher",
    "load_demonstrations",
    "save_demonstrations",
]
