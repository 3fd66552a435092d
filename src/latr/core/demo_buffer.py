"""The demonstration buffer D_demo (paper III-B): state transitions observed while teaching.

It has the replay buffer's transition layout (s, a, r, s', terminated, truncated) so that the
learner updates from it with its *own* update rule (paper III-D). The teacher's actions are not
observed (paper III-E): ``actions`` hold the action estimator's latest estimates, rewritten for
every stored transition by :meth:`DemonstrationBuffer.relabel` at the end of each episode
(Algorithm 4, lines 3-4). Until the first relabelling the buffer is not ``labelled`` and must not
be sampled for updates.

Capacity is bounded: when full, the oldest transitions are overwritten (a ring, like the
replay buffer). A teaching larger than the capacity keeps its last ``capacity`` transitions.
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path
from typing import NamedTuple, Protocol

import numpy as np

from latr.core.teacher import Demonstration, TeachingError

_FIELDS = ("observations", "next_observations", "actions", "rewards", "terminated", "truncated")


class DemoTransitions(NamedTuple):
    """A batch of demonstration transitions (numpy), shapes ``[B, ...]``."""

    observations: np.ndarray
    actions: np.ndarray
    next_observations: np.ndarray
    rewards: np.ndarray
    terminated: np.ndarray
    truncated: np.ndarray


class ActionLabeller(Protocol):
    """What :meth:`DemonstrationBuffer.relabel` needs from an estimator: f(s, s') -> a."""

    def predict(self, obs: np.ndarray, next_obs: np.ndarray) -> np.ndarray:
        """Estimated actions ``[N, *action_shape]`` for transitions ``[N, *obs_shape]``."""
        ...


class DemonstrationBuffer:
    """Bounded store of demonstration transitions whose actions are filled in by an estimator.

    Args:
        capacity: maximum number of transitions kept (>= 1).
        obs_shape: shape of one state.
        action_shape: shape of one stored action, as the replay buffer stores it
            (``(1,)`` for a Discrete space, ``(action_dim,)`` for a Box).
        action_dtype: dtype of stored actions (int64 for Discrete, float32 for Box).
    """

    def __init__(
        self,
        capacity: int,
        obs_shape: tuple[int, ...],
        action_shape: tuple[int, ...],
        action_dtype: np.dtype | type = np.float32,
    ) -> None:
        if capacity < 1:
            raise ValueError(f"demonstration buffer capacity must be >= 1, got {capacity}")
        self.capacity = int(capacity)
        self.obs_shape = tuple(obs_shape)
        self.action_shape = tuple(action_shape)
        self.observations = np.zeros((self.capacity, *self.obs_shape), dtype=np.float32)
        self.next_observations = np.zeros_like(self.observations)
        self.actions = np.zeros((self.capacity, *self.action_shape), dtype=action_dtype)
        self.rewards = np.zeros(self.capacity, dtype=np.float32)
        self.terminated = np.zeros(self.capacity, dtype=np.float32)
        self.truncated = np.zeros(self.capacity, dtype=np.float32)
        # True teacher actions where the source knew them; for evaluating the estimator only.
        self.hidden_actions = np.zeros_like(self.actions)
        self.hidden_known = np.zeros(self.capacity, dtype=bool)
        self.pos = 0
        self.full = False
        self.labelled = False
        self.n_demonstrations = 0

    def __len__(self) -> int:
        return self.capacity if self.full else self.pos

    def add(self, demo: Demonstration) -> int:
        """Store a teaching's transitions (actions unknown until :meth:`relabel`).

        Returns:
            the number of transitions written.
        """
        if tuple(demo.obs.shape[1:]) != self.obs_shape:
            raise TeachingError(
                f"demonstration states have shape {demo.obs.shape[1:]}, the buffer holds "
                f"{self.obs_shape}"
            )
        n = len(demo)
        start = max(0, n - self.capacity)
        idx = (self.pos + np.arange(n - start)) % self.capacity
        self.observations[idx] = demo.obs[start:]
        self.next_observations[idx] = demo.next_obs[start:]
        self.rewards[idx] = demo.rewards[start:]
        self.terminated[idx] = demo.terminated[start:]
        self.truncated[idx] = demo.truncated[start:]
        self.actions[idx] = 0
        if demo.hidden_actions is not None:
            self.hidden_actions[idx] = np.reshape(
                demo.hidden_actions[start:], (-1, *self.action_shape)
            )
            self.hidden_known[idx] = True
        else:
            self.hidden_known[idx] = False
        written = n - start
        self.full = self.full or self.pos + written >= self.capacity
        self.pos = (self.pos + written) % self.capacity
        self.labelled = False  # new rows carry no estimate yet
        self.n_demonstrations += 1
        return written

    def relabel(self, estimator: ActionLabeller) -> None:
        """Algorithm 4, lines 3-4: estimate the teacher's action of every stored transition."""
        n = len(self)
        if n == 0:
            return
        est = estimator.predict(self.observations[:n], self.next_observations[:n])
        self.actions[:n] = np.reshape(est, (n, *self.action_shape))
        self.labelled = True

    def sample(self, batch_size: int, rng: np.random.Generator) -> DemoTransitions:
        """Uniform minibatch of stored transitions (with replacement, as the replay buffer)."""
        if not self.labelled:
            raise RuntimeError(
                "the demonstration buffer has not been labelled by the estimator yet"
            )
        return self.get(rng.integers(0, len(self), size=batch_size))

    def get(self, idx: np.ndarray) -> DemoTransitions:
        """Transitions at rows ``idx``."""
        return DemoTransitions(
            self.observations[idx],
            self.actions[idx],
            self.next_observations[idx],
            self.rewards[idx],
            self.terminated[idx],
            self.truncated[idx],
        )

    def label_accuracy(self) -> float | None:
        """Fraction (Discrete) of estimated actions equal to the hidden true ones, if known."""
        n = len(self)
        known = self.hidden_known[:n]
        if not self.labelled or not known.any():
            return None
        est, true = self.actions[:n][known], self.hidden_actions[:n][known]
        if np.issubdtype(self.actions.dtype, np.integer):
            return float(np.mean(np.all(est == true, axis=-1)))
        return float(-np.mean((est - true) ** 2))

    # ---- persistence ---------------------------------------------------------------------
    def save(self, path: str | Path) -> None:
        """Write the used rows to a compressed ``.npz`` file atomically (temp file, rename)."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=path.name, suffix=".tmp")
        try:
            with os.fdopen(fd, "wb") as f:
                n = len(self)
                np.savez_compressed(
                    f,
                    **{k: getattr(self, k)[:n] for k in _FIELDS},
                    hidden_actions=self.hidden_actions[:n],
                    hidden_known=self.hidden_known[:n],
                    meta=np.array(
                        [
                            self.capacity,
                            self.pos,
                            int(self.full),
                            int(self.labelled),
                            self.n_demonstrations,
                        ]
                    ),
                )
            os.replace(tmp, path)
        except BaseException:
            Path(tmp).unlink(missing_ok=True)
            raise

    @classmethod
    def load(cls, path: str | Path) -> DemonstrationBuffer:
        """Read a buffer written by :meth:`save`; raise :class:`TeachingError` if corrupt."""
        try:
            with np.load(path, allow_pickle=False) as z:
                data = {k: z[k] for k in z.files}
        except (OSError, ValueError, EOFError) as err:
            raise TeachingError(f"cannot read demonstration buffer {path}: {err}") from err
        missing = [k for k in (*_FIELDS, "meta") if k not in data]
        if missing:
            raise TeachingError(f"demonstration buffer {path} lacks {missing}; expected {_FIELDS}")
        capacity, pos, full, labelled, n_demo = (int(v) for v in data["meta"])
        obs = data["observations"]
        buf = cls(capacity, obs.shape[1:], data["actions"].shape[1:], data["actions"].dtype)
        n = capacity if full else pos
        for k in (*_FIELDS, "hidden_actions", "hidden_known"):
            if k in data and data[k].shape[0] != n:
                raise TeachingError(
                    f"demonstration buffer {path}: {k} has {data[k].shape[0]} rows, expected {n}"
                )
            if k in data:
                getattr(buf, k)[:n] = data[k]
        buf.pos, buf.full, buf.labelled, buf.n_demonstrations = (
            pos,
            bool(full),
            bool(labelled),
            n_demo,
        )
        return buf
