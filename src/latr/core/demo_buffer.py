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

import zipfile
import zlib
from pathlib import Path
from typing import Any, NamedTuple, Protocol

import numpy as np

from latr.core.atomic import atomic_write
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

    def estimate(self, obs: np.ndarray, next_obs: np.ndarray) -> Any:
        """Estimated ``.actions [N, *action_shape]`` and ``.clipped [N]`` of transitions.

        ``clipped`` marks the rows whose estimate had to be clipped into the action bounds.
        """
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
        self.clipped_fraction = 0.0  # of the last relabelling (Box actions)
        self.version = 0  # counts the changes of the stored rows (for copies of them)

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
        self.version += 1
        self.n_demonstrations += 1
        return written

    def relabel(self, estimator: ActionLabeller) -> None:
        """Algorithm 4, lines 3-4: estimate the teacher's action of every stored transition."""
        n = len(self)
        if n == 0:
            return
        est = estimator.estimate(self.observations[:n], self.next_observations[:n])
        self.actions[:n] = np.reshape(est.actions, (n, *self.action_shape))
        self.clipped_fraction = float(np.mean(est.clipped))
        self.labelled = True
        self.version += 1

    def label_with_hidden(self) -> None:
        """An ablation of Algorithm 4: label every stored transition with the teacher's true action.

        For diagnosis only (how much do wrong estimates cost?): a real teacher's actions are
        not observable. Every stored transition must know its hidden action.

        Raises:
            ValueError: a stored transition whose teacher did not record its action.
        """
        n = len(self)
        if n == 0:
            return
        if not self.hidden_known[:n].all():
            raise ValueError(
                f"{int((~self.hidden_known[:n]).sum())} of {n} demonstration transitions have no "
                "recorded teacher action; labels from the hidden actions need a teacher that "
                "records them (Demonstration.hidden_actions)"
            )
        self.actions[:n] = self.hidden_actions[:n]
        self.clipped_fraction = 0.0
        self.labelled = True
        self.version += 1

    def sample(self, batch_size: int, rng: np.random.Generator) -> DemoTransitions:
        """Uniform minibatch of stored transitions (with replacement, as the replay buffer)."""
        return self.get(self.sample_rows(batch_size, rng))

    def sample_rows(self, batch_size: int, rng: np.random.Generator) -> np.ndarray:
        """The rows :meth:`sample` draws: uniform, with replacement, from ``rng``."""
        if not self.labelled:
            raise RuntimeError(
                "the demonstration buffer has not been labelled by the estimator yet"
            )
        return rng.integers(0, len(self), size=batch_size)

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

    def get_n_step(
        self, idx: np.ndarray, n_steps: int, gamma: float
    ) -> tuple[DemoTransitions, np.ndarray]:
        """Rows ``idx`` with ``n_steps``-step returns over their demonstration's next frames.

        Row i's reward becomes ``sum_k gamma^k r_(i+k)`` over up to ``n_steps`` frames, stopping
        after a frame that ended the episode (terminated or truncated), at the newest row, or
        where the next row does not continue the frame (its state is not this frame's next
        state: another demonstration); its next state, ``terminated`` and ``truncated`` are the
        last frame's. As SB3's ``NStepReplayBuffer`` does for the replay.

        Returns:
            the transitions and each row's discount of the bootstrapped value, ``gamma^m``
            for the ``m`` frames summed, ``float32 [B]``.
        """
        if isinstance(n_steps, bool) or int(n_steps) < 1:
            raise ValueError(f"n_steps must be >= 1, got {n_steps!r}")
        idx = np.asarray(idx, dtype=np.int64)
        size, cap = len(self), self.capacity
        oldest = self.pos if self.full else 0
        age = (idx - oldest) % cap  # place of each row in the order of insertion
        rewards = np.zeros(len(idx), dtype=np.float64)
        discount = np.ones(len(idx), dtype=np.float64)
        last = idx.copy()
        going = np.ones(len(idx), dtype=bool)
        for k in range(int(n_steps)):
            rows = (idx + k) % cap
            if k:
                going &= age + k < size
                going &= np.all(
                    self.observations[rows] == self.next_observations[last],
                    axis=tuple(range(1, self.observations.ndim)),
                )
            rewards[going] += discount[going] * self.rewards[rows[going]]
            discount[going] *= gamma
            last[going] = rows[going]
            going &= (self.terminated[rows] == 0) & (self.truncated[rows] == 0)
        batch = DemoTransitions(
            self.observations[idx],
            self.actions[idx],
            self.next_observations[last],
            rewards.astype(np.float32),
            self.terminated[last],
            self.truncated[last],
        )
        return batch, discount.astype(np.float32)

    def label_accuracy(self) -> float | None:
        """Discrete actions: fraction of estimated actions equal to the hidden true ones.

        None for Box actions (see :meth:`label_mse`) and where no true action is known.
        """
        known = self._known()
        if known is None or not np.issubdtype(self.actions.dtype, np.integer):
            return None
        est, true = self.actions[known], self.hidden_actions[known]
        return float(np.mean(np.all(est == true, axis=-1)))

    def label_mse(self) -> float | None:
        """Box actions: mean squared error of the estimates against the hidden true actions.

        Both are in the buffer's representation; averaged over rows and action dimensions.
        None for Discrete actions (see :meth:`label_accuracy`) and where no true action is known.
        """
        known = self._known()
        if known is None or np.issubdtype(self.actions.dtype, np.integer):
            return None
        est, true = self.actions[known], self.hidden_actions[known]
        return float(np.mean((est.astype(np.float64) - true) ** 2))

    def _known(self) -> np.ndarray | None:
        """Rows with a known true action, or None if there are none or no labels yet."""
        n = len(self)
        if not self.labelled or not self.hidden_known[:n].any():
            return None
        return np.flatnonzero(self.hidden_known[:n])

    # ---- persistence ---------------------------------------------------------------------
    def arrays(self) -> dict[str, np.ndarray]:
        """The used rows and counters as named arrays (what :meth:`save` writes)."""
        n = len(self)
        return {
            **{k: getattr(self, k)[:n] for k in _FIELDS},
            "hidden_actions": self.hidden_actions[:n],
            "hidden_known": self.hidden_known[:n],
            "meta": np.array(
                [self.capacity, self.pos, int(self.full), int(self.labelled), self.n_demonstrations]
            ),
        }

    def save(self, path: str | Path) -> None:
        """Write the used rows to a compressed ``.npz`` file atomically (temp file, rename)."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        with atomic_write(path) as f:
            np.savez_compressed(f, **self.arrays())  # type: ignore[arg-type]

    @classmethod
    def load(cls, path: str | Path) -> DemonstrationBuffer:
        """Read a buffer written by :meth:`save`; raise :class:`TeachingError` if corrupt."""
        try:
            with np.load(path, allow_pickle=False) as z:
                data = {k: z[k] for k in z.files}
        except (
            OSError,
            ValueError,
            EOFError,
            KeyError,
            MemoryError,  # a corrupt .npy header can claim a huge shape
            NotImplementedError,  # a corrupt zip header can name an unknown compression
            TypeError,  # a single .npy array, not an .npz: no context manager
            zipfile.BadZipFile,
            zlib.error,
        ) as err:
            raise TeachingError(f"cannot read demonstration buffer {path}: {err}") from err
        return cls.from_arrays(data, str(path))

    @classmethod
    def from_arrays(
        cls,
        data: dict[str, np.ndarray],
        where: str,
        obs_shape: tuple[int, ...] | None = None,
        action_shape: tuple[int, ...] | None = None,
        action_dtype: np.dtype | type | None = None,
        max_capacity: int | None = None,
    ) -> DemonstrationBuffer:
        """Rebuild a buffer from :meth:`arrays`, checking every array.

        The arrays are checked against each other and, where given, against the shapes the
        learner expects.

        Args:
            data: the arrays.
            where: the file's name for messages.
            obs_shape: the learner's state shape.
            action_shape: the learner's stored action shape.
            action_dtype: the learner's stored action dtype.
            max_capacity: the largest capacity accepted (the learner's own).

        Raises:
            TeachingError: a missing array, or shapes, dtypes or counters that do not fit.
        """

        def bad(what: str) -> TeachingError:
            return TeachingError(f"demonstration buffer {where}: {what}")

        missing = [k for k in (*_FIELDS, "meta", "hidden_actions", "hidden_known") if k not in data]
        if missing:
            raise bad(f"lacks {missing}; expected {(*_FIELDS, 'hidden_actions', 'hidden_known')}")
        meta = data["meta"]
        if meta.shape != (5,) or not np.issubdtype(meta.dtype, np.integer):
            raise bad(f"meta has shape {meta.shape} and dtype {meta.dtype}, needs 5 integers")
        capacity, pos, full, labelled, n_demo = (int(v) for v in meta)
        limit = max_capacity if max_capacity is not None else capacity
        if not (1 <= capacity <= limit and 0 <= pos < capacity and n_demo >= 0):
            raise bad(f"counters capacity={capacity}, pos={pos}, demonstrations={n_demo} invalid")
        n = capacity if full else pos
        obs, actions = data["observations"], data["actions"]
        expected = {
            "observations": (n, *(obs.shape[1:] if obs_shape is None else obs_shape)),
            "actions": (n, *(actions.shape[1:] if action_shape is None else action_shape)),
        }
        expected["next_observations"] = expected["observations"]
        expected["hidden_actions"] = expected["actions"]
        for k in ("rewards", "terminated", "truncated", "hidden_known"):
            expected[k] = (n,)
        for k, shape in expected.items():
            if data[k].shape != shape:
                raise bad(f"{k} has shape {data[k].shape}, the learner needs {shape}")
        if action_dtype is not None and actions.dtype != np.dtype(action_dtype):
            raise bad(f"actions have dtype {actions.dtype}, the learner stores {action_dtype}")
        for k in ("observations", "next_observations", "rewards"):
            if not np.issubdtype(data[k].dtype, np.floating) or not np.all(np.isfinite(data[k])):
                raise bad(f"{k} must be finite floats")
        buf = cls(capacity, obs.shape[1:], actions.shape[1:], actions.dtype)
        for k in (*_FIELDS, "hidden_actions", "hidden_known"):
            getattr(buf, k)[:n] = data[k]
        buf.pos, buf.full, buf.labelled, buf.n_demonstrations = (
            pos,
            bool(full),
            bool(labelled),
            n_demo,
        )
        return buf
