"""The kanna's outcome per constant press, and how a push on the arms reaches the wrists.

Usage: ``python scripts/kanna_press_map.py`` (about two minutes). Its output is quoted in the
README's kanna section and in :mod:`latr.envs.tools.kanna`: one stroke per constant press pair
(right, left) from an unplaned board (seed 0), then teaching strokes on ``F_def`` with a
constant world force on each upper arm or forearm (ramped in over 10 frames; z < 0 is down),
the mean wrist press from frame 11.
"""

import numpy as np

from latr.envs.tools.kanna import KannaConfig, KannaEnv

PRESS_FEATURES = (16, 18)  # the newest frame's right and left press in the 20-D state
PAIRS = (
    (0, 0),
    (2, 2),
    (4, 4),
    (10, 10),
    (20, 20),
    (20, 10),
    (3, 12),
    (5, 15),
    (10, 20),
    (15, 30),
    (30, 30),
    (40, 40),
)


def main() -> None:
    """Print the press map and the teaching transmission."""
    env = KannaEnv(KannaConfig())
    print("press right/left [N] -> reward, shaving length [mm], skip share, dug in, fell")
    for right, left in PAIRS:
        env.reset(seed=0)
        while True:
            _, reward, terminated, truncated, info = env.step_target(np.array([right, left], float))
            if terminated or truncated:
                break
        s = info["stroke"]
        print(
            f"{right:3d}/{left:<3d} -> {reward:+.0f}, {1e3 * s['shaving_length']:5.1f} mm, "
            f"skip {s['skip_share']:.2f}, dug in {s['dug_in']}, fell {info['fell']}"
        )
    print("push per arm (right, left) -> mean wrist press right/left [N], reward, frames played")
    cases = (
        ("upper arms", ("rarm_link2", "larm_link2"), (0, 0, -40), (0, 0, -40)),
        ("upper arms", ("rarm_link2", "larm_link2"), (10, 0, 0), (10, 0, 0)),
        ("upper arms", ("rarm_link2", "larm_link2"), (20, 0, 0), (20, 0, 0)),
        ("forearms", ("rarm_link3", "larm_link3"), (0, 0, 0), (0, 0, 0)),
        ("forearms", ("rarm_link3", "larm_link3"), (0, 0, 20), (0, 0, 0)),
        ("forearms", ("rarm_link3", "larm_link3"), (0, 0, 40), (0, 0, 0)),
        ("forearms", ("rarm_link3", "larm_link3"), (0, 0, 0), (0, 0, -40)),
        ("forearms", ("rarm_link3", "larm_link3"), (0, 0, 0), (0, 0, -80)),
        ("forearms", ("rarm_link3", "larm_link3"), (0, 0, 40), (0, 0, -100)),
    )
    for label, bodies, right_push, left_push in cases:
        arm_env = KannaEnv(KannaConfig(teacher_bodies=bodies))
        force = np.array([right_push, left_push], float)

        def push(k, state, force=force):
            return force * min(1.0, k / 10)

        run = arm_env.run_teaching(push, seed=0)
        press = run.states[11:, list(PRESS_FEATURES)].mean(axis=0)
        print(
            f"{label:10s} {right_push} / {left_push} N -> {press[0]:5.1f} / {press[1]:5.1f} N, "
            f"{run.rewards.sum():+.0f}, {len(run.rewards)} frames"
        )


if __name__ == "__main__":
    main()
