"""DQN on the kanna with one setting changed: does the collapse of Fig. 11 depend on it?

Usage: ``python scripts/kanna_dqn_diagnostic.py VARIANT OUT_DIR`` with VARIANT one of
``lr1e-4`` (Adam's learning rate 1e-4 instead of 1e-3), ``target1000`` (target network copied
every 1000 frames instead of 100), ``gamma095`` (the paper's pendulum gamma 0.95 instead of
0.99), ``observe_plan`` (the state also holds the press targets and the pull's phase,
``KannaConfig.observe_plan``) or ``truncated`` (the pull's end truncates instead of terminating,
as before ``KannaConfig.stroke_end_terminal``). One seed (0), 400 episodes, no teaching: a
diagnostic of the learner, not a reproduction (about 7 minutes). The logs and summaries quoted
in ``docs/results/kanna/README.md`` are in ``docs/results/kanna/diagnostic/`` (pulls that end
terminated) and ``docs/results/kanna/before_terminal/diagnostic/`` (truncated).
"""

import sys
from dataclasses import replace
from pathlib import Path

from latr.experiments.kanna_reproduction import ENV_ID, INFO_KEYS, KannaSettings
from latr.experiments.runner import TrainSpec, run_training


def main() -> None:
    """Train the variant into OUT_DIR."""
    name, out = sys.argv[1], Path(sys.argv[2])
    s = KannaSettings()
    variants = {
        "lr1e-4": (replace(s.dqn, learning_rate=1e-4), s.env),
        "target1000": (replace(s.dqn, target_update_interval=1000), s.env),
        "gamma095": (replace(s.dqn, gamma=0.95), s.env),
        "observe_plan": (s.dqn, replace(s.env, observe_plan=True)),
        "truncated": (s.dqn, replace(s.env, stroke_end_terminal=False)),
    }
    if name not in variants:
        raise SystemExit(f"unknown variant {name!r}; valid: {', '.join(variants)}")
    dqn, env = variants[name]
    spec = TrainSpec(
        env_id=ENV_ID,
        algorithm="dqn",
        latr=None,
        seed=0,
        episodes=s.episodes,
        dqn=dqn,
        env_kwargs={"config": env},
        info_keys=INFO_KEYS,
    )
    run_training(spec, out, teacher=None)


if __name__ == "__main__":
    main()
