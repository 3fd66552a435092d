"""A plate of the bookshelf planed by scripted presses instead of a learned skill.

Usage: ``python scripts/bookshelf_plate_scripted.py RIGHT LEFT``: every pull raises the right
(tail) hand's press target by 1 N per frame for its first RIGHT frames and the left (head)
hand's for its first LEFT frames, then keeps both (from ``F_def``'s 4 N per hand: 1 and 11
give 5 / 15 N, 6 and 16 give 10 / 20 N). The plate job is :class:`latr.experiments.bookshelf.
PlateJob`'s default, seed 0, as ``latr bookshelf`` plays it. Prints each stroke's edge and the
part's measurements against the tolerance: whether the job can be met by a press that the
expert's criterion calls good (``docs/results/bookshelf/scripted_plate.txt``).
"""

import sys
from typing import Any

import numpy as np

from latr.experiments import bookshelf

UP, KEEP = 0, 2
"""Indices of the action steps +1 N and 0 N (``KannaConfig.action_steps``)."""


def main() -> None:
    """Plane one plate with the scripted presses and print what was measured."""
    right_up, left_up = int(sys.argv[1]), int(sys.argv[2])
    frames = 60

    def scripted(tool: str, path: Any, env: Any) -> bookshelf.Skill:
        played = [0]

        def act(obs: np.ndarray) -> int:
            i = played[0] % frames
            played[0] += 1
            right = UP if i < right_up else KEEP
            left = UP if i < left_up else KEEP
            return right * 5 + left

        return act

    bookshelf.load_skill = scripted
    part = bookshelf.plane_plate(
        "plate", bookshelf.PlateJob(), None, 0, bookshelf.Shop(), lambda *a: print(*a, flush=True)
    )
    print(f"presses right / left: {4 + right_up} / {4 + left_up} N")
    print("within tolerance:", part.ok)
    print("measurements:", part.measurements)
    print("problems:", part.problems, "earlier attempts:", part.earlier)


if __name__ == "__main__":
    main()
