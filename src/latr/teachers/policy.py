"""A teacher that runs a trained policy in an environment of its own (paper IV-A).

The paper's pendulum teacher is "a record of the trajectory of a previously trained agent
executing a task" (IV-A-1). :class:`PolicyTeacher` is that agent acting live: it plays one
episode in *its own* environment instance and hands the learner the state transitions only; the
actions it took go to ``Demonstration.hidden_actions`` (evaluation only, paper III-E).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, Protocol, runtime_checkable

import gymnasium as gym
import numpy as np

from latr.core.teacher import Demonstration, TeachingError

SEED_HIGH = 2**31 - 1
"""Exclusive upper bound of the episode seeds a teacher draws from the passed generator."""


@runtime_checkable
class Predictor(Protocol):
    """Anything with Stable-Baselines3's ``predict`` (``BaseAlgorithm``, ``BasePolicy``)."""

    def predict(
        self,
        observation: np.ndarray,
        state: Any = None,
        episode_start: Any = None,
        deterministic: bool = False,
    ) -> tuple[np.ndarray, Any]:
        """Return ``(action, recurrent state)`` for ``observation``."""
        ...


PolicyLike = Predictor | Callable[[np.ndarray], Any]
"""A Stable-Baselines3 model (used greedily) or a plain callable ``obs -> action``."""


def as_action_fn(policy: PolicyLike) -> Callable[[np.ndarray], Any]:
    """Wrap ``policy`` into a deterministic callable ``obs [*obs_shape] -> action``.

    Stable-Baselines3 models act greedily (``predict(obs, deterministic=True)``), so a DQN
    teacher never explores.

    Raises:
        TeachingError: when ``policy`` is neither a model with ``predict`` nor callable.
    """
    if isinstance(policy, Predictor):
        model = policy

        def act(obs: np.ndarray) -> Any:
            action, _ = model.predict(obs, deterministic=True)
            return action

        return act
    if callable(policy):
        return policy
    raise TeachingError(
        f"policy must be a Stable-Baselines3 model (with .predict) or a callable obs -> action, "
        f"got {type(policy).__name__}"
    )


def to_env_action(action: Any, action_space: gym.Space) -> Any:
    """Convert a policy's output (numpy scalar / 0-d array for Discrete) to the env's type."""
    if isinstance(action_space, gym.spaces.Discrete):
        return int(np.asarray(action).reshape(()))
    return np.asarray(action, dtype=getattr(action_space, "dtype", None))


class PolicyTeacher:
    """Demonstrations by a trained policy acting in its own environment.

    Args:
        policy: a Stable-Baselines3 model (greedy) or a callable ``obs -> action``.
        env: a Gymnasium id (made here) or an env instance owned by the teacher — never the
            learner's env, whose episode the teaching would otherwise disturb.
        seed: seeds the env's action space. Episodes are not seeded by it: each
            ``demonstrate`` call draws its reset seed from the generator it is given.
        success_only: if true, an episode that did not end with ``info["is_success"]`` is a
            failed teaching (``None``, paper III-B "teaching was not successful").
        max_frames: safety cap on an episode's length for envs without their own time limit.
        source: label stored in each ``Demonstration.source``.

    Raises:
        TeachingError: when a Stable-Baselines3 policy's spaces differ from the env's.
    """

    def __init__(
        self,
        policy: PolicyLike,
        env: str | gym.Env,
        seed: int = 0,
        success_only: bool = True,
        max_frames: int = 10_000,
        source: str = "policy",
    ) -> None:
        self._act = as_action_fn(policy)
        if isinstance(env, str):
            env = gym.make(env)
        if not isinstance(env, gym.Env):
            raise TeachingError(
                f"env must be a Gymnasium id or gym.Env instance, got {type(env).__name__}"
            )
        self.env = env
        self.observation_space: gym.Space = env.observation_space
        self.action_space: gym.Space = env.action_space
        for name in ("observation_space", "action_space"):
            model_space = getattr(policy, name, None)
            if model_space is not None and model_space != getattr(self, name):
                raise TeachingError(
                    f"the policy's {name} {model_space} does not match its environment's "
                    f"{getattr(self, name)}"
                )
        self.action_space.seed(seed)
        self.success_only = success_only
        self.max_frames = int(max_frames)
        self.source = source

    def demonstrate(self, rng: np.random.Generator) -> Demonstration | None:
        """Play one episode seeded from ``rng`` and return its state transitions.

        Args:
            rng: the learner's generator; one integer (the episode's reset seed) is drawn.

        Returns:
            The episode as a :class:`Demonstration` (true actions in ``hidden_actions`` only,
            the reset seed in ``info["seed"]``), or ``None`` when ``success_only`` and the
            episode failed.

        Raises:
            TeachingError: when ``success_only`` but the env reports no ``is_success``.
        """
        seed = int(rng.integers(SEED_HIGH))
        obs, info = self.env.reset(seed=seed)
        rows: dict[str, list[Any]] = {
            k: [] for k in ("obs", "next_obs", "rewards", "terminated", "truncated", "actions")
        }
        for _ in range(self.max_frames):
            action = to_env_action(self._act(obs), self.action_space)
            obs2, reward, terminated, truncated, info = self.env.step(action)
            rows["obs"].append(np.array(obs, copy=True))
            rows["next_obs"].append(np.array(obs2, copy=True))
            rows["rewards"].append(float(reward))
            rows["terminated"].append(bool(terminated))
            rows["truncated"].append(bool(truncated))
            rows["actions"].append(action)
            obs = obs2
            if terminated or truncated:
                break
        else:
            rows["truncated"][-1] = True  # cut by the teacher's own cap
        if self.success_only:
            if "is_success" not in info:
                raise TeachingError(
                    "success_only=True needs an env that reports info['is_success'] at the end "
                    "of an episode (e.g. latr/SparseCartPole-v0); pass success_only=False"
                )
            if not info["is_success"]:
                return None  # teaching failed: not stored (paper III-B)
        obs_dtype = getattr(self.observation_space, "dtype", None) or np.float32
        return Demonstration(
            obs=np.asarray(rows["obs"], dtype=obs_dtype),
            next_obs=np.asarray(rows["next_obs"], dtype=obs_dtype),
            rewards=np.asarray(rows["rewards"], dtype=np.float32),
            terminated=np.asarray(rows["terminated"], dtype=bool),
            truncated=np.asarray(rows["truncated"], dtype=bool),
            hidden_actions=np.asarray(rows["actions"]),
            source=self.source,
            info={"seed": float(seed), "is_success": float(bool(info.get("is_success", False)))},
        )
