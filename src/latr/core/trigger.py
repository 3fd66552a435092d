"""Judgment of demonstration necessity: ``checkTeaching`` (paper III-C, Algorithm 2).

Every ``interval`` (m) episodes the learner compares the mean reward of the last ``window`` (k)
episodes, R_{k;0}, with the mean of the k + 1 episodes before them, R_{2k;k}, and asks for a
teaching when the reward has not improved enough.

Reading of Algorithm 2, line 4: ``R_{2k;k} <- (r_{t-2k} + ... + r_{t-k}) / k + 1`` sums the k + 1
episode rewards r_{t-2k} .. r_{t-k}; we read the ``/k + 1`` as the mean over those k + 1 values.
Line 3 averages the k rewards r_{t-(k-1)} .. r_t, so the windows do not overlap and r_{t-k}
belongs to the past window only. Hence at least 2k + 1 episode rewards must exist before any
request can be made.

Two rules turn the two means into a decision:

``rule="paper"`` (default, reproduces Table I): request when ``R_{k;0} / R_{2k;k} <= ir``.
    The ratio loses its meaning when rewards are negative (from -1 to -0.5 gives 0.5, read as
    "worse") or when R_{2k;k} = 0. The zero case is defined here: with R_{2k;k} = 0 the ratio is
    +inf if R_{k;0} > 0 (improved), -inf if R_{k;0} < 0 (worse) and 1 if both are 0 (no change).
``rule="sign_aware"``: the relative improvement against |R_{2k;k}|,
    ``1 + (R_{k;0} - R_{2k;k}) / |R_{2k;k}|``, compared with ir in the same way. It equals the
    paper's ratio whenever R_{2k;k} > 0 and keeps "bigger is better" when R_{2k;k} < 0. The zero
    case is the same as above.

Ties: the paper requests when the ratio is *at most* ir (``<=``, the default). With episode
rewards of +-1, as in the pendulum, the two window means are often equal (both windows all
successes gives a ratio of exactly 1), and at ir = 1 every such tie is a request. ``strict=True``
requests only when the ratio is *below* ir, so that a tie counts as "improved enough". The
choice changes the request count at ir = 1 by a large factor when rewards sit at -1 or +1
(``latr reproduce trigger`` measures it); ``<=`` is what Algorithm 2 prints and stays the
default.

The paper's limits hold under both rules and both comparisons: ir = inf requests at every
check, and ir = 0 never requests ("the robot performs a trial and error by itself every
time"), even when a negative ratio would be <= 0.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np
import numpy.typing as npt

Rule = Literal["paper", "sign_aware"]
RULES: tuple[Rule, ...] = ("paper", "sign_aware")


class TriggerConfigError(ValueError):
    """Invalid parameters of :class:`TeachingTrigger`."""


def window_means(episode_rewards: Sequence[float], window: int) -> tuple[float, float] | None:
    """Return (R_{k;0}, R_{2k;k}) of Algorithm 2, or ``None`` if fewer than 2k + 1 rewards exist.

    Args:
        episode_rewards: total reward of every finished episode, oldest first, ``[E]``.
        window: k.
    """
    if len(episode_rewards) < 2 * window + 1:
        return None
    r = np.asarray(episode_rewards[-(2 * window + 1) :], dtype=np.float64)
    recent = float(r[window + 1 :].mean())  # r_{t-(k-1)} .. r_t: k values
    past = float(r[: window + 1].mean())  # r_{t-2k} .. r_{t-k}: k + 1 values
    return recent, past


def improvement_ratio(recent: float, past: float, rule: Rule = "paper") -> float:
    """The quantity compared with ir: R_{k;0}/R_{2k;k} (``paper``) or its sign-aware form.

    Args:
        recent: R_{k;0}.
        past: R_{2k;k}.
        rule: ``"paper"`` or ``"sign_aware"`` (see the module docstring).
    """
    return float(improvement_ratios(np.float64(recent), np.float64(past), rule))


def improvement_ratios(
    recent: npt.ArrayLike, past: npt.ArrayLike, rule: Rule = "paper"
) -> np.ndarray:
    """Element-wise :func:`improvement_ratio` of equally shaped arrays of R_{k;0} and R_{2k;k}."""
    if rule not in RULES:
        raise TriggerConfigError(f"unknown rule {rule!r}; valid rules: {', '.join(RULES)}")
    rec = np.asarray(recent, dtype=np.float64)
    pst = np.asarray(past, dtype=np.float64)
    zero = pst == 0.0
    safe = np.where(zero, 1.0, pst)
    ratio = rec / safe if rule == "paper" else 1.0 + (rec - safe) / np.abs(safe)
    # R_{2k;k} = 0: +inf if the recent mean is positive (improved), -inf if negative, 1 if 0.
    zero_case = np.where(rec > 0.0, np.inf, np.where(rec < 0.0, -np.inf, 1.0))
    return np.where(zero, zero_case, ratio)


@dataclass(frozen=True)
class TeachingTrigger:
    """``checkTeaching`` with the interval test of Algorithm 1, line 4.

    Attributes:
        window: k, the number of episodes in each compared window (paper IV-A: 5).
        improve_threshold: ir >= 0; request when the ratio is <= ir (IV-A: 0.5, 1, 10).
        interval: m, check only when the upcoming episode's index is a multiple of m (IV-A: 5).
        rule: ``"paper"`` (default) or ``"sign_aware"``; see the module docstring.
        strict: request when the ratio is < ir instead of <= ir (Algorithm 2 prints <=).
    """

    window: int = 5
    improve_threshold: float = 1.0
    interval: int = 5
    rule: Rule = "paper"
    strict: bool = False

    def __post_init__(self) -> None:
        if not isinstance(self.window, int | np.integer) or self.window < 1:
            raise TriggerConfigError(f"window k must be an integer >= 1, got {self.window!r}")
        if not isinstance(self.interval, int | np.integer) or self.interval < 1:
            raise TriggerConfigError(f"interval m must be an integer >= 1, got {self.interval!r}")
        ir = self.improve_threshold
        if not isinstance(ir, int | float | np.floating) or math.isnan(ir) or ir < 0:
            raise TriggerConfigError(
                f"improve threshold ir must be a number in [0, inf], got {self.improve_threshold!r}"
            )
        if self.rule not in RULES:
            raise TriggerConfigError(f"unknown rule {self.rule!r}; valid rules: {', '.join(RULES)}")
        if not isinstance(self.strict, bool | np.bool_):
            raise TriggerConfigError(f"strict must be True or False, got {self.strict!r}")

    def needs_teaching(self, episode_rewards: Sequence[float]) -> bool:
        """Algorithm 2 alone: True when the reward did not improve enough (needs 2k + 1 rewards)."""
        if self.improve_threshold == 0:
            return False
        means = window_means(episode_rewards, self.window)
        if means is None:
            return False
        if math.isinf(self.improve_threshold):
            return True
        return bool(self._below(np.float64(improvement_ratio(*means, rule=self.rule))))

    def _below(self, ratio: npt.ArrayLike) -> np.ndarray:
        """The comparison of Algorithm 2, line 5: ratio <= ir (or < ir when ``strict``)."""
        ratio = np.asarray(ratio)
        if self.strict:
            return ratio < self.improve_threshold
        return ratio <= self.improve_threshold

    def should_request(self, episode_rewards: Sequence[float], episode: int) -> bool:
        """Algorithm 1, line 4: ``checkTeaching(D_exp) and e mod m == 0``.

        Args:
            episode_rewards: total rewards of the finished episodes, oldest first.
            episode: e, the 1-based index of the episode about to start.
        """
        return episode % self.interval == 0 and self.needs_teaching(episode_rewards)

    def replay(self, rewards: np.ndarray) -> np.ndarray:
        """The requests this trigger would make along fixed episode-reward sequences.

        Vectorised :meth:`should_request` over whole runs: entry ``[i, e - 1]`` is
        ``should_request(rewards[i, : e - 1], e)`` for the episode e = 1 .. E about to start.
        The answer ignores that a teaching changes the rewards that follow it, so it judges a
        reward sequence, not a learner.

        Args:
            rewards: total reward of each episode, ``[n, E]`` (or ``[E]`` for one sequence).

        Returns:
            bool array of the same shape as ``rewards``.
        """
        r = np.asarray(rewards, dtype=np.float64)
        one = r.ndim == 1
        r = np.atleast_2d(r)
        if r.ndim != 2:
            raise ValueError(f"rewards must be [E] or [n, E], got shape {np.shape(rewards)}")
        n, episodes = r.shape
        k = self.window
        out = np.zeros((n, episodes), dtype=bool)
        e = np.arange(1, episodes + 1)
        done = e - 1  # finished episodes before episode e
        checked = (e % self.interval == 0) & (done >= 2 * k + 1)
        if self.improve_threshold == 0 or not checked.any():
            return out[0] if one else out
        idx = done[checked]
        if math.isinf(self.improve_threshold):
            out[:, checked] = True
        else:
            # Means over the same slices window_means() takes: k recent, k + 1 past values.
            recent = np.stack([r[:, j - k : j].mean(axis=1) for j in idx], axis=1)
            past = np.stack([r[:, j - 2 * k - 1 : j - k].mean(axis=1) for j in idx], axis=1)
            out[:, checked] = self._below(improvement_ratios(recent, past, self.rule))
        return out[0] if one else out
