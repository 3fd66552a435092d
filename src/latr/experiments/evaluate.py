"""Success of trained agents outside training: greedy, and under the training's epsilon.

The learning curves of Fig. 3 are training episodes, played epsilon-greedily (epsilon = 0.2).
Under that noise even the expert teacher stands 195 frames in only part of its episodes, so
the curves understate what an agent has learned. ``latr evaluate DIR`` plays each saved agent
of a run (or of every finished run of a sweep) on fresh seeded episodes, greedily and with
epsilon-greedy noise, and writes ``evaluation.csv`` / ``evaluation.md`` beside them.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

import latr.envs  # noqa: F401  (registers the project's environments)
from latr.experiments.files import check_writable_dir, write_text_atomic
from latr.experiments.runner import check_env_id
from latr.experiments.tables import markdown_row, markdown_table, write_rows_csv
from latr.learners.sb3 import LATRError, load_agent

EVAL_SEED = 100_000
"""First reset seed of evaluation episodes, apart from training seeds."""


def success_rate(
    act: Any, env_id: str, n_episodes: int, epsilon: float, rng: np.random.Generator
) -> float:
    """Fraction of ``n_episodes`` ending with ``info["is_success"]``.

    Args:
        act: a model with SB3's ``predict`` (used greedily) or a callable obs -> action.
        env_id: a registered Gymnasium id whose env reports ``is_success``.
        n_episodes: episodes to play (reset seeds ``EVAL_SEED + i``).
        epsilon: probability of a uniformly random action per frame.
        rng: generator of the random actions.
    """
    env = gym.make(env_id)
    policy = (lambda o: act.predict(o, deterministic=True)[0]) if hasattr(act, "predict") else act
    wins = 0
    for i in range(n_episodes):
        obs, _ = env.reset(seed=EVAL_SEED + i)
        done, info = False, dict[str, Any]()
        while not done:
            if rng.random() < epsilon:
                action = int(rng.integers(env.action_space.n))  # type: ignore[attr-defined]
            else:
                action = int(np.asarray(policy(obs)).item())
            obs, _, terminated, truncated, info = env.step(action)
            done = terminated or truncated
        wins += bool(info.get("is_success", False))
    env.close()
    return wins / n_episodes


def run_dirs(path: Path) -> list[Path]:
    """The finished runs under ``path`` (itself, or ``path/runs/<algo>/seed<N>``)."""
    if (path / "agent").is_dir():
        return [path]
    found = sorted(p.parent for p in path.glob("runs/*/seed*/agent") if (p / "latr.json").is_file())
    if not found:
        raise FileNotFoundError(
            f"no saved agent under {path} (expected agent/ or runs/*/seed*/agent)"
        )
    return found


def evaluate(
    path: str | Path,
    env_id: str = "latr/SparseCartPole-v0",
    n_episodes: int = 50,
    epsilons: Sequence[float] = (0.0, 0.2),
    seed: int = 0,
) -> list[dict[str, Any]]:
    """Evaluate every saved agent under ``path``; writes ``evaluation.csv`` and ``.md`` there.

    Every agent is loaded and checked against ``env_id`` before any episode is played.

    Raises:
        FileNotFoundError: no saved agent under ``path``.
        LATRError: a bad setting, a corrupt agent, or an agent made for other spaces.
        OutputError: ``path`` is not writable.
    """
    path = Path(path)
    if n_episodes < 1:
        raise LATRError(f"episodes must be >= 1, got {n_episodes}")
    if not epsilons or any(not 0.0 <= e <= 1.0 for e in epsilons):
        raise LATRError(f"epsilon must lie in [0, 1], got {list(epsilons)}")
    check_env_id(env_id)
    env = gym.make(env_id)
    if not isinstance(env.action_space, gym.spaces.Discrete):
        raise LATRError(
            f"evaluation plays Discrete actions; {env_id} has the action space {env.action_space}"
        )
    dirs = run_dirs(path)
    check_writable_dir(path, "run directory")
    models = []
    for d in dirs:
        model = load_agent(d / "agent")
        for name in ("observation_space", "action_space"):
            if getattr(model, name) != getattr(env, name):
                raise LATRError(
                    f"{d / 'agent'} was trained with the {name.replace('_', ' ')} "
                    f"{getattr(model, name)}, {env_id} has {getattr(env, name)}; give its --env"
                )
        models.append((d, model))
    env.close()
    rows = []
    for d, model in models:
        row: dict[str, Any] = {"run": str(d.relative_to(path)) if d != path else d.name}
        for eps in epsilons:
            rng = np.random.default_rng(seed)
            row[f"success_eps{eps:g}"] = success_rate(model, env_id, n_episodes, eps, rng)
        rows.append(row)
    write_rows_csv(path / "evaluation.csv", rows)
    write_text_atomic(path / "evaluation.md", evaluation_markdown(rows, n_episodes))
    return rows


def evaluation_markdown(rows: list[dict[str, Any]], n_episodes: int) -> str:
    """Per-run table and, for a sweep, the mean per algorithm (``runs/<algo>/seed<N>``)."""
    header = list(rows[0])
    lines = [
        f"# Success of the trained agents on {n_episodes} fresh episodes",
        "",
        *markdown_table(header, ([r[h] for h in header] for r in rows)),
    ]
    groups: dict[str, list[dict[str, Any]]] = {}
    for r in rows:
        parts = str(r["run"]).split("/")
        if len(parts) == 3 and parts[0] == "runs":
            groups.setdefault(parts[1], []).append(r)
    if groups:
        cols = header[1:]
        lines += [
            "",
            "Mean per algorithm (and how many of its agents succeed in >= 90 % of the episodes):",
            "",
            *markdown_table(["algorithm", "agents", *cols], []),
        ]
        for algo, rs in groups.items():
            cells = []
            for c in cols:
                vals = [float(r[c]) for r in rs]
                cells.append(f"{np.mean(vals):.3f} ({sum(v >= 0.9 for v in vals)})")
            lines.append(markdown_row([algo, len(rs), *cells]))
    return "\n".join(lines) + "\n"
