"""The kanna's outcome per constant press, and how a push on the upper arms reaches the wrists.

Usage: ``python scripts/kanna_press_map.py`` (about a minute). Its output is quoted in the
README's kanna section: one stroke per constant press pair (right, left) from an unplaned
board (seed 0), then teaching strokes on ``F_def`` with a constant push on both upper arms
(ramped in over 10 frames), the mean wrist press from frame 11.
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
    print("push on each upper arm -> mean wrist press right/left [N], frames played")
    for label, direction in (("none", (0, 0, 0)), ("down", (0, 0, -1)), ("forward", (1, 0, 0))):
        for magnitude in (10, 20) if label != "none" else (0,):
            force = np.array(direction, float) * magnitude

            def push(k, state, force=force):
                return np.vstack([force, force]) * min(1.0, k / 10)

            run = env.run_teaching(push, seed=0)
            press = run.states[11:, list(PRESS_FEATURES)].mean(axis=0)
            print(
                f"{label:8s} {magnitude:3d} N -> {press[0]:5.1f} / {press[1]:5.1f} N, "
                f"{len(run.rewards)} frames"
            )


if __name__ == "__main__":
    main()
