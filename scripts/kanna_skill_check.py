"""A kanna skill's greedy stroke, and what its strokes leave on a bookshelf plate.

Usage: ``python scripts/kanna_skill_check.py MODEL [--shifts MM,MM,...] [--teachings N]``
(MODEL: a run's ``agent/model.zip``, or ``-`` for the shipped skill):

1. one greedy stroke on the training board (``latr/Kanna-v0``'s default, seed 0): the expert's
   verdict, the length shaved, the share of the pull that skipped, the mean thickness;
2. the bookshelf's plate job (``PlateJob()``) played stroke after stroke, at most
   ``max_strokes``, the stroke's motion shifted along the board by the next of ``--shifts``
   (default 0) each time; per stroke the edge's depth over the stretch, then its 5-mm bins;
3. with ``--teachings N``, the share of the pull that skipped in each of N teachings of the
   simulated person (``KannaTeacher``, generators seeded 0 .. N - 1).

The numbers quoted in ``docs/results/kanna/README.md``'s section on the bookshelf's plates.
"""

import argparse
from typing import Any

import numpy as np

from latr.envs.tools.kanna import KannaConfig, KannaEnv, stroke_plan
from latr.experiments.bookshelf import PlateJob, Shop, load_skill, plate_config
from latr.teachers.kinesthetic_kanna import KannaTeacher


def greedy_stroke(model: str | None) -> None:
    """Part 1: the skill's stroke on the training board."""
    env = KannaEnv(KannaConfig())
    act = load_skill("kanna", model, env)
    obs, _ = env.reset(seed=0)
    done, info = False, dict[str, Any]()
    while not done:
        obs, _, terminated, truncated, info = env.step(act(obs))
        done = terminated or truncated
    s = info["stroke"]
    print(
        f"greedy stroke: success {info['is_success']} {info['failures']}, shaved "
        f"{100 * s['shaving_length']:.1f} cm, skipped on {100 * s['skip_share']:.0f} % of the "
        f"pull, {1e6 * s['mean_thickness']:.0f} um thick"
    )


def plate(model: str | None, shifts_mm: list[float]) -> None:
    """Part 2: the plate job, stroke after stroke."""
    job = PlateJob()
    config = plate_config(job)
    planer = config.planer
    env = KannaEnv(config)
    act = load_skill("kanna", model, env)
    x = env.kanna.bin_x
    inside = (x >= job.stretch[0]) & (x <= job.stretch[1])
    rng, shop = np.random.default_rng(0), Shop()
    depth = env.kanna.profile[inside]
    for k in range(job.max_strokes):
        lowered = float(env.kanna.profile[inside].mean())
        shift = 1e-3 * shifts_mm[k % len(shifts_mm)]
        top = planer.board_top - lowered
        env.replan(stroke_plan(config.stroke, config.sim.scene, top, (shift, 0.0)))
        info = shop.stroke(env, act, int(rng.integers(2**31)))
        depth = env.kanna.profile[inside]
        print(
            f"plate stroke {k + 1} (shift {1e3 * shift:+.0f} mm): judged good "
            f"{info['is_success']}, edge {1e6 * depth.min():.0f}-{1e6 * depth.max():.0f} um, "
            f"flat to {1e6 * np.ptp(depth):.0f} um"
        )
        if depth.max() > job.depth + job.tolerance or depth.min() >= job.depth - job.tolerance:
            break
    print(f"plate bins [um] over {job.stretch} m: {np.round(1e6 * depth).astype(int).tolist()}")


def teachings(n: int) -> None:
    """Part 3: how much of the pull the person's strokes skip."""
    teacher = KannaTeacher(KannaConfig())
    shares: list[float] = []
    run_teaching = teacher.env.run_teaching

    def recorded(*args: Any, **kwargs: Any) -> Any:
        run = run_teaching(*args, **kwargs)
        shares.append(float(run.infos[-1]["stroke"]["skip_share"]))
        return run

    teacher.env.run_teaching = recorded  # type: ignore[method-assign]
    for seed in range(n):
        teacher.demonstrate(np.random.default_rng(seed))
    pct = np.round(100 * np.array(shares)).astype(int).tolist()
    print(f"the person's {n} teachings skipped on {pct} % of the pull")
    print(f"median {100 * np.median(shares):.0f} %")


def main() -> None:
    """Parse the arguments and print the parts asked for."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("model", help="a kanna agent's model.zip, or - for the shipped skill")
    p.add_argument("--shifts", default="0", help="stroke shifts along the board [mm], cycled")
    p.add_argument("--teachings", type=int, default=0, help="teachings of the person to measure")
    a = p.parse_args()
    model = None if a.model == "-" else a.model
    greedy_stroke(model)
    plate(model, [float(v) for v in a.shifts.split(",")])
    if a.teachings:
        teachings(a.teachings)


if __name__ == "__main__":
    main()
