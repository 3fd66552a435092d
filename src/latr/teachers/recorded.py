"""A teacher that replays recorded state-only trajectories from a file (paper IV-A).

The paper's pendulum teacher is "a record of the trajectory of a previously trained agent
executing a task" (IV-A-1). The record is a NumPy ``.npz`` file of transitions, one row per
frame, episodes stored one after the other:

| key              | dtype   | shape              | meaning                                      |
|------------------|---------|--------------------|----------------------------------------------|
| ``obs``          | float   | ``[N, *obs_shape]``| state s_t                                    |
| ``next_obs``     | float   | ``[N, *obs_shape]``| state s_{t+1}                                |
| ``rewards``      | float   | ``[N]``            | reward r_t                                   |
| ``terminated``   | bool    | ``[N]``            | s_{t+1} is terminal                          |
| ``truncated``    | bool    | ``[N]``            | the episode was cut after s_{t+1}            |
| ``episode``      | int     | ``[N]``            | episode index 0, 0, ..., 1, 1, ..., E-1      |
| ``hidden_actions``| any    | ``[N, ...]``       | optional; the teacher's true actions,        |
|                  |         |                    | **evaluation only** (paper III-E: never used |
|                  |         |                    | for learning)                                |
| ``episode_seed`` | int     | ``[E]``            | optional; each episode's ``reset`` seed      |
| ``source``       | str     | ``[E]``            | optional; where each episode came from       |
| ``format_version``| int    | ``[]``             | optional; 1                                  |

Every episode's last row, and no other, has ``terminated`` or ``truncated`` set. Loading
validates all of it and raises :class:`~latr.core.teacher.TeachingError` naming the expected
layout; saving writes a temporary file and ``os.replace``-s it, so nothing half-written remains.
"""

from __future__ import annotations

import os
import zipfile
import zlib
from importlib.resources import files
from pathlib import Path

import gymnasium as gym
import numpy as np

from latr.core.atomic import atomic_write
from latr.core.teacher import Demonstration, TeachingError

FORMAT_VERSION = 1
"""Version of the demonstration file layout written by :func:`save_demonstrations`."""

REQUIRED_KEYS = ("obs", "next_obs", "rewards", "terminated", "truncated", "episode")
"""Arrays every demonstration file has."""

OPTIONAL_KEYS = ("hidden_actions", "episode_seed", "source", "format_version")
"""Arrays a demonstration file may have."""

LAYOUT = (
    "obs [N, *obs_shape] float, next_obs [N, *obs_shape] float, rewards [N] float, "
    "terminated [N] bool, truncated [N] bool, episode [N] int (0, 0, ..., E-1), "
    "optional hidden_actions [N, ...], episode_seed [E] int, source [E] str"
)
"""The expected layout, quoted in error messages."""


def default_pendulum_expert_path() -> Path:
    """Path of the shipped pendulum expert (``latr/data/pendulum_expert.zip``, SB3 DQN)."""
    return Path(str(files("latr").joinpath("data", "pendulum_expert.zip")))


def default_pendulum_demos_path() -> Path:
    """Path of the shipped expert episodes (``latr/data/pendulum_expert_demos.npz``)."""
    return Path(str(files("latr").joinpath("data", "pendulum_expert_demos.npz")))


def _pack(demos: list[Demonstration]) -> dict[str, np.ndarray]:
    """Concatenate demonstrations into the file's arrays; raise on inconsistent ones."""
    if not demos:
        raise TeachingError("no demonstrations to save: pass at least one Demonstration")
    shapes = {d.obs.shape[1:] for d in demos}
    if len(shapes) != 1:
        raise TeachingError(f"demonstrations have different state shapes {sorted(shapes)}")
    with_actions = [d.hidden_actions is not None for d in demos]
    if any(with_actions) and not all(with_actions):
        raise TeachingError("either all demonstrations carry hidden_actions or none does")
    for i, d in enumerate(demos):
        ends = np.logical_or(d.terminated, d.truncated)
        if not ends[-1] or ends[:-1].any():
            raise TeachingError(
                f"demonstration {i} must be one episode: terminated or truncated on its last "
                "transition and on no other"
            )
    arrays = {
        "obs": np.concatenate([d.obs for d in demos]).astype(np.float32, copy=False),
        "next_obs": np.concatenate([d.next_obs for d in demos]).astype(np.float32, copy=False),
        "rewards": np.concatenate([d.rewards for d in demos]).astype(np.float32, copy=False),
        "terminated": np.concatenate([d.terminated for d in demos]).astype(bool),
        "truncated": np.concatenate([d.truncated for d in demos]).astype(bool),
        "episode": np.concatenate([np.full(len(d), i, np.int64) for i, d in enumerate(demos)]),
        "source": np.array([d.source for d in demos], dtype=np.str_),
        "format_version": np.array(FORMAT_VERSION, dtype=np.int64),
    }
    if all(with_actions):
        arrays["hidden_actions"] = np.concatenate([np.asarray(d.hidden_actions) for d in demos])
    if all("seed" in d.info for d in demos):
        arrays["episode_seed"] = np.array([int(d.info["seed"]) for d in demos], dtype=np.int64)
    return arrays


def save_demonstrations(demos: list[Demonstration], path: str | os.PathLike[str]) -> Path:
    """Write ``demos`` to ``path`` (compressed npz, layout in the module docstring).

    The file is written to a temporary name in the same folder and moved into place with
    ``os.replace``: a crash or an error leaves either the old file or none, never a partial one.

    Returns:
        The path written.

    Raises:
        TeachingError: when the demonstrations are empty or inconsistent.
    """
    path = Path(path)
    arrays = _pack(demos)
    path.parent.mkdir(parents=True, exist_ok=True)
    with atomic_write(path) as f:
        np.savez_compressed(f, **arrays)  # type: ignore[arg-type]
    return path


def _read_npz(path: Path) -> dict[str, np.ndarray]:
    """Read every array of an npz (no pickles), turning any read failure into TeachingError."""
    if not path.is_file():
        raise TeachingError(f"no demonstration file at {path}")
    try:
        data = np.load(path, allow_pickle=False)
        if not isinstance(data, np.lib.npyio.NpzFile):
            raise TeachingError(f"{path} is a single .npy array, not an .npz of {LAYOUT}")
        with data:
            return {k: np.asarray(data[k]) for k in data.files}
    except TeachingError:
        raise
    except (
        zipfile.BadZipFile,
        zlib.error,
        ValueError,
        OSError,
        EOFError,
        KeyError,
        NotImplementedError,  # a damaged zip header can name an unknown compression
        MemoryError,  # a damaged .npy header can claim a huge shape
    ) as err:
        raise TeachingError(f"{path} is not a readable .npz demonstration file ({err})") from err


def load_demonstrations(path: str | os.PathLike[str]) -> list[Demonstration]:
    """Load and validate a demonstration file; one :class:`Demonstration` per episode.

    The returned arrays are read-only views, so a teacher can hand them out without copies.

    Raises:
        TeachingError: the file is missing, not an npz, lacks a key, or has wrong shapes,
            dtypes, non-finite values, or episodes that do not end exactly once; the message
            names the expected layout.
    """
    path = Path(path)
    data = _read_npz(path)

    def bad(what: str) -> TeachingError:
        return TeachingError(f"{path}: {what}; expected {LAYOUT}")

    missing = [k for k in REQUIRED_KEYS if k not in data]
    if missing:
        raise bad(f"missing key(s) {missing} (found {sorted(data)})")
    obs, next_obs = data["obs"], data["next_obs"]
    if obs.ndim < 2 or len(obs) == 0:
        raise bad(f"obs has shape {obs.shape}, needs [N >= 1, *obs_shape]")
    n = len(obs)
    if next_obs.shape != obs.shape:
        raise bad(f"next_obs has shape {next_obs.shape}, obs has {obs.shape}")
    for key in ("rewards", "terminated", "truncated", "episode"):
        if data[key].shape != (n,):
            raise bad(f"{key} has shape {data[key].shape}, needs ({n},)")
    for key in ("obs", "next_obs", "rewards"):
        if not np.issubdtype(data[key].dtype, np.floating):
            raise bad(f"{key} has dtype {data[key].dtype}, needs a float dtype")
        if not np.all(np.isfinite(data[key])):
            raise bad(f"{key} contains NaN or inf")
    for key in ("terminated", "truncated"):
        if data[key].dtype != np.bool_:
            raise bad(f"{key} has dtype {data[key].dtype}, needs bool")
    episode = data["episode"]
    if not np.issubdtype(episode.dtype, np.integer):
        raise bad(f"episode has dtype {episode.dtype}, needs an integer dtype")
    if episode[0] != 0 or not np.all(np.isin(np.diff(episode), (0, 1))):
        raise bad("episode indices must start at 0 and grow by 0 or 1 from row to row")
    n_episodes = int(episode[-1]) + 1
    starts = np.searchsorted(episode, np.arange(n_episodes))
    stops = np.append(starts[1:], n)
    ends = np.logical_or(data["terminated"], data["truncated"])
    expected_ends = np.zeros(n, dtype=bool)
    expected_ends[stops - 1] = True
    if not np.array_equal(ends, expected_ends):
        rows = np.flatnonzero(ends != expected_ends)[:5].tolist()
        raise bad(
            f"each episode must end (terminated or truncated) on its last row only; rows {rows} "
            "disagree"
        )
    if "hidden_actions" in data and len(data["hidden_actions"]) != n:
        raise bad(f"hidden_actions has {len(data['hidden_actions'])} rows, needs {n}")
    for key in ("episode_seed", "source"):
        if key in data and data[key].shape != (n_episodes,):
            raise bad(f"{key} has shape {data[key].shape}, needs ({n_episodes},)")
    if "format_version" in data and int(data["format_version"]) > FORMAT_VERSION:
        raise bad(f"format_version {int(data['format_version'])} is newer than {FORMAT_VERSION}")

    for array in data.values():
        array.setflags(write=False)
    demos = []
    for e, (a, b) in enumerate(zip(starts, stops, strict=True)):
        info = {"seed": float(data["episode_seed"][e])} if "episode_seed" in data else {}
        demos.append(
            Demonstration(
                obs=obs[a:b],
                next_obs=next_obs[a:b],
                rewards=data["rewards"][a:b],
                terminated=data["terminated"][a:b],
                truncated=data["truncated"][a:b],
                hidden_actions=data["hidden_actions"][a:b] if "hidden_actions" in data else None,
                source=str(data["source"][e]) if "source" in data else f"{path.name}#{e}",
                info=info,
            )
        )
    return demos


class RecordedTeacher:
    """Replays recorded episodes: each teaching is one episode drawn with the learner's rng.

    Args:
        path: a demonstration file (layout in the module docstring), or a Minari dataset
            directory (:mod:`latr.teachers.minari_io`).
        observation_space: the learner's observation space; the states must fit its shape.
        action_space: the learner's action space; recorded ``hidden_actions`` must lie in it.

    Raises:
        TeachingError: when the file is invalid or does not fit the spaces.
    """

    def __init__(
        self,
        path: str | os.PathLike[str],
        observation_space: gym.Space,
        action_space: gym.Space,
    ) -> None:
        from latr.teachers.minari_io import is_minari_dataset, load_minari

        self.path = Path(path)
        self.observation_space = observation_space
        self.action_space = action_space
        if is_minari_dataset(self.path):
            self.demos = load_minari(self.path)
        else:
            self.demos = load_demonstrations(self.path)
        for i, demo in enumerate(self.demos):
            try:
                demo.check_space(observation_space)
            except TeachingError as err:
                raise TeachingError(f"{self.path}, episode {i}: {err}") from err
            if demo.hidden_actions is not None:
                outside = [a for a in demo.hidden_actions if not action_space.contains(_item(a))]
                if outside:
                    raise TeachingError(
                        f"{self.path}, episode {i}: recorded action {outside[0]!r} is not in the "
                        f"action space {action_space}"
                    )

    def __len__(self) -> int:
        return len(self.demos)

    def demonstrate(self, rng: np.random.Generator) -> Demonstration:
        """Return one recorded episode, chosen uniformly with ``rng`` (with replacement)."""
        return self.demos[int(rng.integers(len(self.demos)))]


def _item(action: np.ndarray) -> object:
    """A recorded action as the space expects it (Python int for Discrete rows)."""
    return action.item() if action.ndim == 0 and np.issubdtype(action.dtype, np.integer) else action


def default_pendulum_teacher(
    observation_space: gym.Space | None = None, action_space: gym.Space | None = None
) -> RecordedTeacher:
    """The paper's pendulum teacher: the shipped record of the trained expert (IV-A-1).

    Args:
        observation_space: the learner's (default: ``latr/SparseCartPole-v0``'s).
        action_space: the learner's (default: ``latr/SparseCartPole-v0``'s).
    """
    from latr.envs.pendulum import SparseCartPoleEnv

    env = SparseCartPoleEnv()
    return RecordedTeacher(
        default_pendulum_demos_path(),
        env.observation_space if observation_space is None else observation_space,
        env.action_space if action_space is None else action_space,
    )
