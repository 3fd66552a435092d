"""Demonstrations as Minari datasets (the offline-RL community's format).

:func:`save_minari` writes a list of :class:`~latr.core.teacher.Demonstration` (one episode
each) as a Minari dataset directory; :func:`load_minari` reads one back, and
:class:`~latr.teachers.recorded.RecordedTeacher` replays it (``--teacher recorded:DIR``).
``latr demos to-minari`` converts a demonstration file (by default the shipped pendulum
record) into one.

Layout: Minari's own (``DIR/data/main_data.hdf5`` and ``DIR/data/metadata.json``; install
``minari`` and ``h5py``: ``pip install "latr[minari]"``). Minari stores an action per step. A
demonstration's actions are the teacher's only where it recorded them (``hidden_actions``);
where it did not (a person, a state-only record), the dataset is **state-only**: its actions
are placeholders (the action space's zero), and the metadata says so in ``latr_state_only``
(``true``), so that no one trains on them. Loading gives the placeholders back as unknown
(``hidden_actions=None``). Every episode's last step ends it (``terminated`` or ``truncated``),
as Minari requires.

Reading never runs code from the dataset: the data are HDF5 arrays and the metadata JSON; the
environment spec is parsed, never instantiated.
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from latr.core.teacher import Demonstration, TeachingError

STATE_ONLY_KEY = "latr_state_only"
"""Metadata entry: true when the dataset's actions are placeholders (the teacher's unknown)."""
INSTALL = 'install the Minari extra: pip install "latr[minari]" (minari and h5py)'
"""What to do when Minari is missing."""


def _minari() -> Any:
    try:
        import minari
    except ImportError as err:
        raise TeachingError(f"Minari datasets need the minari package; {INSTALL}") from err
    return minari


def save_minari(
    demos: list[Demonstration],
    path: str | os.PathLike[str],
    observation_space: gym.Space[Any],
    action_space: gym.Space[Any],
    dataset_id: str = "latr/demonstrations-v0",
    description: str = "",
) -> Path:
    """Write ``demos`` as the Minari dataset directory ``path`` (which must not exist).

    Args:
        demos: the episodes (each one :class:`Demonstration`), at least one.
        path: the dataset's directory (Minari's ``data/`` goes inside).
        observation_space: the environment's observation space.
        action_space: the environment's action space (the actions' placeholder is its zero
            where the teacher's actions are unknown).
        dataset_id: Minari's id of the dataset, ``namespace/name-vN``.
        description: free text kept in the metadata.

    Returns:
        ``path``.

    Raises:
        TeachingError: no demonstrations, ``path`` exists, a demonstration that does not fit
            the spaces, some with and some without actions, or Minari missing.
    """
    minari = _minari()
    from minari.dataset.minari_dataset import MinariDataset
    from minari.dataset.minari_storage import MinariStorage

    out = Path(path)
    if not demos:
        raise TeachingError("save_minari needs at least one demonstration")
    if out.exists():
        raise TeachingError(f"{out} exists; a Minari dataset is written into a new directory")
    known = {d.hidden_actions is not None for d in demos}
    if len(known) > 1:
        raise TeachingError(
            "some demonstrations carry the teacher's actions and some do not; save them as "
            "two datasets (one state-only)"
        )
    state_only = not known.pop()
    episodes = []
    for i, d in enumerate(demos):
        try:
            d.check_space(observation_space)
        except TeachingError as err:
            raise TeachingError(f"demonstration {i}: {err}") from err
        n = len(d)
        shape = tuple(action_space.shape or ())
        if state_only:
            actions = np.zeros((n, *shape), dtype=action_space.dtype)
        else:
            assert d.hidden_actions is not None
            actions = np.asarray(d.hidden_actions).reshape(n, *shape)
        terminated = np.asarray(d.terminated, dtype=bool).copy()
        truncated = np.asarray(d.truncated, dtype=bool).copy()
        if not (terminated[-1] or truncated[-1]):
            truncated[-1] = True  # Minari's episodes end with their last step
        episodes.append(
            {
                "observations": np.concatenate([d.obs, d.next_obs[-1:]]).astype(
                    getattr(observation_space, "dtype", None) or np.float32
                ),
                "actions": actions,
                "rewards": np.asarray(d.rewards, dtype=np.float64),
                "terminations": terminated,
                "truncations": truncated,
            }
        )
    out.mkdir(parents=True)
    data = out / "data"
    storage = MinariStorage.new(
        data,
        observation_space=observation_space,
        action_space=action_space,
        data_format="hdf5",
    )
    from minari.data_collector.episode_buffer import EpisodeBuffer

    buffers = [
        EpisodeBuffer(
            observations=ep["observations"],
            actions=ep["actions"],
            rewards=ep["rewards"],
            terminations=ep["terminations"],
            truncations=ep["truncations"],
        )
        for ep in episodes
    ]
    storage.update_episodes(buffers)
    storage.update_metadata(
        {
            "dataset_id": dataset_id,
            "minari_version": f"{minari.__version__}",
            "algorithm_name": "latr demonstrations",
            "description": description,
            STATE_ONLY_KEY: state_only,
            "latr_sources": json.dumps(sorted({d.source for d in demos})),
        }
    )
    MinariDataset(data)  # refuses anything Minari could not read back
    return out


def load_minari(path: str | os.PathLike[str]) -> list[Demonstration]:
    """The episodes of the Minari dataset directory ``path`` as demonstrations.

    State-only datasets (``latr_state_only``) give ``hidden_actions=None``; others give the
    recorded actions as ``hidden_actions`` (evaluation only: LATR never learns from them).

    Raises:
        TeachingError: no dataset at ``path``, an unreadable one, or Minari missing.
    """
    _minari()
    from minari.dataset.minari_dataset import MinariDataset

    root = Path(path)
    data = root / "data" if (root / "data").is_dir() else root
    if not (data / "metadata.json").is_file():
        raise TeachingError(
            f"{root} holds no Minari dataset (no data/metadata.json); write one with "
            "latr demos to-minari or latr.teachers.minari_io.save_minari"
        )
    try:
        dataset = MinariDataset(data)
        meta = json.loads((data / "metadata.json").read_text())
        episodes = list(dataset.iterate_episodes())
    except (OSError, ValueError, KeyError, AssertionError, TypeError) as err:
        raise TeachingError(f"{root}: not a readable Minari dataset ({err})") from err
    state_only = bool(meta.get(STATE_ONLY_KEY, False))
    demos = []
    for ep in episodes:
        obs = np.asarray(ep.observations)
        demos.append(
            Demonstration(
                obs=obs[:-1],
                next_obs=obs[1:],
                rewards=np.asarray(ep.rewards, dtype=np.float32),
                terminated=np.asarray(ep.terminations, dtype=bool),
                truncated=np.asarray(ep.truncations, dtype=bool),
                hidden_actions=None if state_only else np.asarray(ep.actions),
                source=f"minari:{meta.get('dataset_id', root.name)}",
            )
        )
    if not demos:
        raise TeachingError(f"{root}: the Minari dataset holds no episodes")
    return demos


def is_minari_dataset(path: str | os.PathLike[str]) -> bool:
    """Whether ``path`` is a Minari dataset directory (``data/metadata.json`` inside)."""
    p = Path(path)
    return (p / "data" / "metadata.json").is_file() or (p / "metadata.json").is_file()


__all__ = ["STATE_ONLY_KEY", "is_minari_dataset", "load_minari", "save_minari"]
