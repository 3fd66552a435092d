"""DQN on the kanna with settings changed: does the collapse of Fig. 11 depend on them?

Usage: ``python scripts/kanna_dqn_diagnostic.py VARIANT OUT_DIR [SEED]`` with VARIANT one or more
changes joined with ``+``: ``lr1e-4`` (Adam's learning rate 1e-4 instead of 1e-3),
``target1000`` (target network copied every 1000 frames instead of 100), ``gamma095`` (the
paper's pendulum gamma 0.95 instead of 0.99), ``double`` (Double DQN's target), ``nstep<N>``
(N-step returns, ``DQNSettings.n_steps``), ``plan`` or ``observe_plan`` (the state also holds
the press targets and the pull's phase, ``KannaConfig.observe_plan``), ``truncated`` (the
pull's end truncates instead of terminating, as before ``KannaConfig.stroke_end_terminal``) or
``skip002`` (the expert accepts at most 2 % skipping, ``ExpertConfig.max_skip_share``, not 20 %);
e.g. ``double+nstep20``. One seed (default 0), 400 episodes, no teaching, the SB3 backend: a
diagnostic of the learner, not a reproduction (3-7 minutes). The logs and summaries quoted in
``docs/results/kanna/README.md`` are in ``docs/results/kanna/diagnostic/`` (pulls that end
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
    seed = int(sys.argv[3]) if len(sys.argv) > 3 else 0
    s = KannaSettings()
    dqn, env = s.dqn, s.env
    changes = {
        "lr1e-4": lambda d, e: (replace(d, learning_rate=1e-4), e),
        "target1000": lambda d, e: (replace(d, target_update_interval=1000), e),
        "gamma095": lambda d, e: (replace(d, gamma=0.95), e),
        "double": lambda d, e: (replace(d, double=True), e),
        "plan": lambda d, e: (d, replace(e, observe_plan=True)),
        "observe_plan": lambda d, e: (d, replace(e, observe_plan=True)),
        "truncated": lambda d, e: (d, replace(e, stroke_end_terminal=False)),
        "skip002": lambda d, e: (d, replace(e, expert=replace(e.expert, max_skip_share=0.02))),
    }
    for change in name.split("+"):
        if change.startswith("nstep") and change[5:].isdigit():
            dqn = replace(dqn, n_steps=int(change[5:]))
        elif change in changes:
            dqn, env = changes[change](dqn, env)
        else:
            raise SystemExit(f"unknown change {change!r}; valid: {', '.join(changes)}, nstep<N>")
    spec = TrainSpec(
        env_id=ENV_ID,
        algorithm="dqn",
        latr=None,
        seed=seed,
        episodes=s.episodes,
        dqn=dqn,
        env_kwargs={"config": env},
        info_keys=INFO_KEYS,
    )
    run_training(spec, out, teacher=None)


if __name__ == "__main__":
    main()
