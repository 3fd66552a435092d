"""Number of policy updates from the demonstration buffer per frame (paper III-D, Algorithm 3).

``N_demo = floor(N_demo_ini - r_d * (e_cur - e_prev))``; no demonstration update while
N_demo < 1. N_demo is high right after a teaching (imitate the teacher, search widely early) and
decays linearly with the episodes since (favour the robot's own recent trial and error).

The paper gives no values for N_demo_ini and r_d; the defaults here (10 and 2, so the extra
updates last m = 5 episodes after a teaching, until the next possible check) are this project's
choice, documented with a sensitivity study in ``docs/results/pendulum``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass


class ScheduleConfigError(ValueError):
    """Invalid parameters of :class:`DemoSchedule`."""


@dataclass(frozen=True)
class DemoSchedule:
    """Algorithm 3, line 2.

    Attributes:
        n_demo_ini: N_demo_ini >= 0, demonstration updates per frame right after a teaching.
        decay_ratio: r_d >= 0, decrease of N_demo per episode since the last teaching.
    """

    n_demo_ini: float = 10.0
    decay_ratio: float = 2.0

    def __post_init__(self) -> None:
        for name in ("n_demo_ini", "decay_ratio"):
            v = getattr(self, name)
            if not isinstance(v, int | float) or not math.isfinite(v) or v < 0:
                raise ScheduleConfigError(f"{name} must be a finite number >= 0, got {v!r}")

    def n_demo(self, e_cur: int, e_prev: int | None) -> int:
        """N_demo for episode ``e_cur`` given the last taught episode ``e_prev`` (None: never).

        Returns 0 when N_demo < 1 (Algorithm 3, line 3) or no teaching happened yet.
        """
        if e_prev is None:
            return 0
        n = math.floor(self.n_demo_ini - self.decay_ratio * (e_cur - e_prev))
        return n if n >= 1 else 0
