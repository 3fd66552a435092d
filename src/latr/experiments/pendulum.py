"""Reproduction of the inverted-pendulum experiment (paper IV-A: Fig. 3 and Table I).

DQN and LATR with ir in {0.5, 1.0, 10.0}, 10 seeds x 750 episodes each, on
``latr/SparseCartPole-v0`` (+1 at the end of an episode that stood >= 195 of 200 frames, -1
otherwise). LATR's teacher is the shipped record of a trained expert
(:func:`latr.teachers.recorded.default_pendulum_teacher`).

The experiment is three modules, whose public names are re-exported here:

- :mod:`latr.experiments.pendulum_results`: the settings (:class:`PendulumSettings`, read back
  by :func:`load_settings`) and the results (Fig. 3, Table I: :func:`write_results`);
- :mod:`latr.experiments.pendulum_sweep`: the runs, in parallel and resumable
  (:func:`reproduce`);
- :mod:`latr.experiments.pendulum_sensitivity`: the sensitivity to N_demo_ini and r_d
  (:func:`sensitivity`).

Output directory layout::

    DIR/settings.json                    the settings of the sweep
    DIR/runs/<algo>/seed<N>/             one run (see latr.experiments.runner), resumable
    DIR/fig3.png                         mean +- 1 sigma learning curves (Fig. 3)
    DIR/table1.csv, DIR/table1.md        average teaching requests beside the paper's (Table I)
"""

from __future__ import annotations

from latr.experiments.pendulum_results import (
    ENV_ID,
    PAPER_EPISODES,
    PAPER_REQUESTS,
    PendulumSettings,
    RunKey,
    algo_name,
    load_settings,
    load_sweep,
    plot_fig3,
    requests_summary,
    settings_from_dict,
    table1_markdown,
    table1_rows,
    write_results,
)
from latr.experiments.pendulum_sensitivity import SENSITIVITY_GRID, sensitivity
from latr.experiments.pendulum_sweep import reproduce, teacher_sha256
from latr.experiments.sweep import WARMUP_ACTIONS, moving_average, plot_reward_band

__all__ = [
    "ENV_ID",
    "PAPER_EPISODES",
    "PAPER_REQUESTS",
    "SENSITIVITY_GRID",
    "WARMUP_ACTIONS",
    "PendulumSettings",
    "RunKey",
    "algo_name",
    "load_settings",
    "load_sweep",
    "moving_average",
    "plot_fig3",
    "plot_reward_band",
    "reproduce",
    "requests_summary",
    "sensitivity",
    "settings_from_dict",
    "table1_markdown",
    "table1_rows",
    "teacher_sha256",
    "write_results",
]
