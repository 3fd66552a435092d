"""Many independent DQN or LATR runs advanced in lockstep in one process (a backend for sweeps).

SB3 spends most of a small Q-network's update in eager PyTorch calls on tiny tensors; the
arithmetic is a few percent of it. Here R independent runs (seeds x settings) share each call:
run r's weights are slice ``[r]`` of tensors shaped ``[R, in, out]``, applied with ``baddbmm``,
so that one forward, backward and Adam step update every run at once. Each run keeps its own

- Q-network and target network (initialised from its seed), Adam moments and step count,
- replay buffer and random generator (epsilon-greedy draws, replay minibatches),
- environment (seeded with the run's seed at the first reset),
- LATR state (:class:`latr.core.loop.LATRLoop`: trigger, schedule, demonstration buffer,
  estimator, teacher, LATR's own generator), driven exactly as the SB3 adapter drives it.

One frame of every run, with the DQN of :mod:`stable_baselines3.dqn` and Algorithm 1::

    act (uniform during the warm-up, then epsilon-greedy)     line 12, per run
    store (s, a, r, s'), terminated apart from truncated      line 13, per run
    copy the target network every ``target_update_interval`` frames
    one update from D_exp (after ``learning_starts`` frames)  line 14, the runs together
    N_demo updates from D_demo                                line 15, sub-step j moves the
                                                              runs whose N_demo > j
    at an episode's end: fit f, relabel, check, teach         lines 17, 4-8, per run

The update is SB3's: Huber loss of Q(s, a) against r + gamma (1 - terminated) max Q_target(s'),
its gradient written out (:func:`huber_grads`, tested against autograd), clipped to a norm of
10 per run, then Adam (lr, betas 0.9/0.999, eps 1e-8) on each run's slice with its own step
count (PyTorch's fused kernel). A run that has played its episodes stops; the others go on.
Random streams are not SB3's, so a run here is not bit-identical to the SB3 backend's run of the
same seed; it is the same algorithm (compared statistically), and a batch of runs equals the
same runs made one at a time in float64 (tested). In float32 the last bits of a run can depend
on which runs share its batch, and a run can then part from its twin late in training.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import numpy as np
import torch

from latr.core.loop import EpisodeRecord, LATRConfig, LATRLoop, ReplayTransitions
from latr.core.teacher import Teacher
from latr.learners.errors import LATRError

MAX_GRAD_NORM = 10.0
"""Gradient clipping of SB3's DQN (``max_grad_norm``)."""
ADAM_BETAS = (0.9, 0.999)
ADAM_EPS = 1e-8
"""Adam's defaults in PyTorch, which SB3's DQN uses."""


@dataclass(frozen=True)
class DQNParams:
    """The DQN every run of a batch shares (SB3's meaning of each; see ``DQNSettings``).

    Attributes:
        net_arch: hidden layer sizes.
        activation: ``"tanh"`` or ``"relu"``.
        gamma: discount.
        epsilon: constant exploration rate.
        learning_rate: Adam's step size.
        batch_size: transitions per minibatch.
        learning_starts: frames of uniformly random actions before the first update.
        target_update_interval: frames between target-network copies.
        double: Double DQN's target (van Hasselt et al., 2016): the online network picks the
            next action, the target network values it; False: SB3's DQN (the target network's
            max).
    """

    net_arch: tuple[int, ...] = (150, 150)
    activation: str = "tanh"
    gamma: float = 0.95
    epsilon: float = 0.2
    learning_rate: float = 1e-3
    batch_size: int = 32
    learning_starts: int = 500
    target_update_interval: int = 100
    double: bool = False

    def __post_init__(self) -> None:
        if self.activation not in ("tanh", "relu"):
            raise LATRError(f"activation must be 'tanh' or 'relu', got {self.activation!r}")


@dataclass(frozen=True)
class RunSpec:
    """One run of a batch.

    Attributes:
        seed: the run's seed (network, generators, environment, LATR's generator).
        latr: LATR's parameters, None for plain DQN.
        teacher: asked on LATR's requests (None: never taught).
    """

    seed: int
    latr: LATRConfig | None = None
    teacher: Teacher | None = None


class _RunLearner:
    """What :class:`LATRLoop` needs from one run (``latr.core.loop.Learner``)."""

    def __init__(self, batch: FastDQN, r: int) -> None:
        self.batch, self.r = batch, r
        self.logged: dict[str, float] = {}

    def replay_transitions(self) -> ReplayTransitions:
        b, r = self.batch, self.r
        n = b.replay_size[r]
        return ReplayTransitions(b.obs_buf[r, :n], b.next_obs_buf[r, :n], b.act_buf[r, :n, None])

    def buffer_actions(self, actions: np.ndarray) -> np.ndarray:
        return actions  # Discrete actions are stored as they are

    def log_value(self, key: str, value: float) -> None:
        self.logged[key] = value


class FastDQN:
    """R independent DQN (or LATR over DQN) runs on a Discrete-action env, in lockstep.

    Args:
        make_env: builds one run's environment (Box observations, Discrete actions).
        runs: the runs.
        dqn: the shared DQN.
        horizon: most frames a run will play (sizes the replay buffers).
        dtype: of the networks and their updates (``torch.float64`` for exactness tests).
    """

    def __init__(
        self,
        make_env: Callable[[], gym.Env],
        runs: Sequence[RunSpec],
        dqn: DQNParams,
        horizon: int,
        dtype: torch.dtype = torch.float32,
    ) -> None:
        if not runs:
            raise LATRError("a batch needs at least one run")
        self.envs = [make_env() for _ in runs]
        space, act_space = self.envs[0].observation_space, self.envs[0].action_space
        if not isinstance(space, gym.spaces.Box) or not isinstance(act_space, gym.spaces.Discrete):
            raise LATRError(f"FastDQN needs Box states and Discrete actions, got {act_space}")
        self.runs, self.dqn, self.dtype = list(runs), dqn, dtype
        self.n_runs, R = len(runs), len(runs)
        self.obs_dim, self.n_actions = int(np.prod(space.shape)), int(act_space.n)
        self.rngs = [np.random.default_rng(spec.seed) for spec in runs]
        sizes = [self.obs_dim, *dqn.net_arch, self.n_actions]
        self.params = _init_params(sizes, [spec.seed for spec in runs], dtype)
        self.target = [p.clone() for p in self.params]
        self.adam_m = [torch.zeros_like(p) for p in self.params]
        self.adam_v = [torch.zeros_like(p) for p in self.params]
        self.adam_steps = torch.zeros(len(self.params), R, dtype=dtype)  # per layer, per run
        # each run's slice of each tensor, as views: Adam updates a subset of runs in place
        self._views = [_slices(t) for t in (self.params, self.adam_m, self.adam_v)]
        self._step_views = [list(row.unbind(0)) for row in self.adam_steps.unbind(0)]
        self.act_fn = torch.tanh if dqn.activation == "tanh" else torch.relu
        cap = int(horizon)
        self.obs_buf = np.zeros((R, cap, self.obs_dim), np.float32)
        self.next_obs_buf = np.zeros_like(self.obs_buf)
        self.act_buf = np.zeros((R, cap), np.int64)
        self.rew_buf = np.zeros((R, cap), np.float32)
        self.term_buf = np.zeros((R, cap), np.float32)
        self.replay_size = np.zeros(R, np.int64)
        self.timesteps = np.zeros(R, np.int64)
        self.learners = [_RunLearner(self, r) for r in range(R)]
        self.loops: list[LATRLoop | None] = [
            None
            if spec.latr is None
            else LATRLoop(spec.latr, space, act_space, spec.teacher, seed=spec.seed)
            for spec in runs
        ]
        self.episodes: list[list[EpisodeRecord]] = [[] for _ in runs]
        self.updates = np.zeros(R, np.int64)  # gradient updates made, replay and demonstration
        # each run's D_demo, copied when its version changed (a teaching, a relabelling), so
        # that one gather draws every mover's minibatch; rows grow as the largest buffer does
        self._demo_seen: list[tuple[Any, int] | None] = [None] * R  # (buffer, its version)
        self._demo: dict[str, np.ndarray] = {
            "obs": np.zeros((R, 0, self.obs_dim), np.float32),
            "act": np.zeros((R, 0), np.int64),
            "r": np.zeros((R, 0), np.float32),
            "next": np.zeros((R, 0, self.obs_dim), np.float32),
            "t": np.zeros((R, 0), np.float32),
        }
        self._obs = np.zeros((R, self.obs_dim), np.float32)
        self._needs_reset = np.ones(R, bool)
        self._ep_return = np.zeros(R)
        self._ep_length = np.zeros(R, np.int64)

    # ---- the networks ----------------------------------------------------------------------
    def q_values(self, params: Sequence[torch.Tensor], x: torch.Tensor) -> torch.Tensor:
        """Q(s, .) of each run: ``x [S, B, obs_dim]`` -> ``[S, B, n_actions]``."""
        h = x
        last = len(params) // 2 - 1
        for i in range(last + 1):
            h = torch.baddbmm(params[2 * i + 1], h, params[2 * i])
            if i < last:
                h = self.act_fn(h)
        return h

    def _update(self, idx: np.ndarray, batch: tuple[torch.Tensor, ...]) -> None:
        """One DQN update of runs ``idx`` (each on its own minibatch ``[S, B, ...]``)."""
        obs, actions, rewards, next_obs, dones = batch
        every = len(idx) == self.n_runs
        ix = torch.as_tensor(idx)
        pick = (lambda t: t) if every else (lambda t: t.index_select(0, ix))
        params = [pick(p) for p in self.params]
        with torch.no_grad():
            target_q = self.q_values([pick(t) for t in self.target], next_obs)
            if self.dqn.double:
                chosen = self.q_values(params, next_obs).argmax(dim=2, keepdim=True)
                next_q = target_q.gather(2, chosen)[..., 0]
            else:
                next_q = target_q.max(dim=2).values
            backup = rewards + (1.0 - dones) * self.dqn.gamma * next_q
            grads = huber_grads(params, obs, actions, backup, self.dqn.activation)
            # clip each run's gradient to a norm of MAX_GRAD_NORM (clip_grad_norm_ per run)
            norms = torch.stack([torch.linalg.vector_norm(g.flatten(1), dim=1) for g in grads])
            coef = (MAX_GRAD_NORM / (torch.linalg.vector_norm(norms, dim=0) + 1e-6)).clamp(max=1.0)
            for g in grads:
                g.mul_(coef.view((-1,) + (1,) * (g.dim() - 1)))
            if every:
                self.adam_steps.add_(1.0)
            else:
                self.adam_steps[:, ix] += 1.0
            if every and bool((self.adam_steps == self.adam_steps[:, :1]).all()):
                # one count for every run: whole layers at once
                steps = [row[0].clone() for row in self._step_views]
                _adam(
                    self.params,
                    list(grads),
                    self.adam_m,
                    self.adam_v,
                    steps,
                    self.dqn.learning_rate,
                )
            else:  # each run's slice, in place, with its own count
                rows = idx.tolist()
                pv, mv, vv = (
                    [views[k][r] for k in range(len(views)) for r in rows] for views in self._views
                )
                gv = [x for g in grads for x in g.unbind(0)]
                steps = [row[r] for row in self._step_views for r in rows]
                _adam(pv, gv, mv, vv, steps, self.dqn.learning_rate)
        self.updates[idx] += 1

    def _replay_batch(self, idx: np.ndarray) -> tuple[torch.Tensor, ...]:
        """A minibatch per run of ``idx`` from its own replay buffer, with its own generator."""
        B = self.dqn.batch_size
        rows = np.stack([self.rngs[r].integers(0, self.replay_size[r], size=B) for r in idx])
        runs = idx[:, None]
        return self._tensors(
            self.obs_buf[runs, rows],
            self.act_buf[runs, rows],
            self.rew_buf[runs, rows],
            self.next_obs_buf[runs, rows],
            self.term_buf[runs, rows],
        )

    def _demo_batch(self, idx: np.ndarray) -> tuple[torch.Tensor, ...]:
        """A minibatch per run of ``idx`` from its D_demo, drawn with LATR's generator.

        The rows are :meth:`LATRLoop.sample_demo`'s draw
        (:meth:`~latr.core.demo_buffer.DemonstrationBuffer.sample_rows`); their contents come
        from the copies :meth:`_copy_demo` keeps.
        """
        B = self.dqn.batch_size
        draws = []
        for r in idx:
            loop = self.loops[r]
            assert loop is not None
            buf, seen = loop.demo_buffer, self._demo_seen[r]
            if seen is None or seen[0] is not buf or seen[1] != buf.version:
                self._copy_demo(r)
            draws.append(buf.sample_rows(B, loop.rng))
        rows = np.stack(draws)
        runs = idx[:, None]
        d = self._demo
        return self._tensors(*(d[k][runs, rows] for k in ("obs", "act", "r", "next", "t")))

    def _copy_demo(self, r: int) -> None:
        """Copy run r's D_demo into the batch's arrays (its rows as its methods left them)."""
        loop = self.loops[r]
        if loop is None:
            return
        buf = loop.demo_buffer
        self._demo_seen[r] = (buf, buf.version)
        n = len(buf)
        d = self._demo
        if n > d["act"].shape[1]:  # grow every run's rows (doubling)
            cap = max(n, 2 * d["act"].shape[1])
            for k, a in d.items():
                grown = np.zeros((a.shape[0], cap, *a.shape[2:]), a.dtype)
                grown[:, : a.shape[1]] = a
                d[k] = grown
        d["obs"][r, :n] = buf.observations[:n].reshape(n, self.obs_dim)
        d["act"][r, :n] = buf.actions[:n].reshape(n)
        d["r"][r, :n] = buf.rewards[:n]
        d["next"][r, :n] = buf.next_observations[:n].reshape(n, self.obs_dim)
        d["t"][r, :n] = buf.terminated[:n]

    def _tensors(self, *arrays: np.ndarray) -> tuple[torch.Tensor, ...]:
        obs, act, rew, nxt, term = arrays
        f = self.dtype
        return (
            torch.as_tensor(obs).to(f),
            torch.as_tensor(act, dtype=torch.int64),
            torch.as_tensor(rew).to(f),
            torch.as_tensor(nxt).to(f),
            torch.as_tensor(term).to(f),
        )

    # ---- Algorithm 1 over the batch ------------------------------------------------------
    def learn_episodes(
        self, n_episodes: int, on_episode: Callable[[int, EpisodeRecord], None] | None = None
    ) -> None:
        """Play until every run has finished ``n_episodes`` more episodes.

        Args:
            n_episodes: episodes per run (>= 1).
            on_episode: called with (run index, its record) at each episode's end.
        """
        if n_episodes < 1:
            raise LATRError(f"n_episodes must be >= 1, got {n_episodes}")
        goal = np.array([len(e) + n_episodes for e in self.episodes])
        for r, loop in enumerate(self.loops):
            if loop is not None:
                loop.last_episode = len(self.episodes[r]) + n_episodes
                if not loop.started:
                    loop.start_episode(self.learners[r])  # lines 4-8 of the first episode
        while True:
            active = np.flatnonzero(np.array([len(e) for e in self.episodes]) < goal)
            if not len(active):
                return
            self.step_frames(active, on_episode)

    def step_frames(
        self,
        active: np.ndarray | None = None,
        on_episode: Callable[[int, EpisodeRecord], None] | None = None,
    ) -> None:
        """Advance the runs ``active`` (default: all) by one frame each, updates included.

        Args:
            active: indices of the runs to advance.
            on_episode: called with (run index, its record) at each episode's end.
        """
        d = self.dqn
        if active is None:
            active = np.arange(self.n_runs)
        for r in active:
            if self._needs_reset[r]:
                first = len(self.episodes[r]) == 0
                obs, _ = self.envs[r].reset(seed=self.runs[r].seed if first else None)
                self._obs[r] = np.asarray(obs, np.float32).reshape(-1)
                self._needs_reset[r] = False
        # line 12: actions
        with torch.no_grad():
            x = torch.as_tensor(self._obs[active, None, :]).to(self.dtype)
            ix = torch.as_tensor(active)
            params = [p.index_select(0, ix) for p in self.params]
            greedy = self.q_values(params, x)[:, 0].argmax(dim=1).numpy()
        ended: list[tuple[int, dict[str, Any]]] = []
        for j, r in enumerate(active):
            rng = self.rngs[r]
            if self.timesteps[r] < d.learning_starts or rng.random() < d.epsilon:
                a = int(rng.integers(self.n_actions))
            else:
                a = int(greedy[j])
            o2, reward, terminated, truncated, info = self.envs[r].step(a)
            o2 = np.asarray(o2, np.float32).reshape(-1)
            n = self.replay_size[r]  # line 13
            if n >= self.obs_buf.shape[1]:
                raise LATRError(f"run {r}: more frames than the horizon {self.obs_buf.shape[1]}")
            self.obs_buf[r, n], self.next_obs_buf[r, n] = self._obs[r], o2
            self.act_buf[r, n], self.rew_buf[r, n] = a, float(reward)
            self.term_buf[r, n] = float(terminated)
            self.replay_size[r] = n + 1
            self.timesteps[r] += 1
            self._ep_return[r] += float(reward)
            self._ep_length[r] += 1
            self._obs[r] = o2
            done = bool(terminated or truncated)
            loop = self.loops[r]
            if loop is not None:
                loop.observe(float(reward), done, dict(info))
            if done:
                ended.append((r, dict(info)))
                self._needs_reset[r] = True
            if self.timesteps[r] % d.target_update_interval == 0:
                for t, p in zip(self.target, self.params, strict=True):
                    t[r] = p[r]
        # line 14: one update from D_exp per run past the warm-up
        learning = active[self.timesteps[active] > d.learning_starts]
        if len(learning):
            self._update(learning, self._replay_batch(learning))
        # line 15: N_demo updates from D_demo; sub-step j moves the runs with N_demo > j
        due = np.zeros(self.n_runs, np.int64)
        for r in active:
            loop = self.loops[r]
            if loop is not None and (
                self.timesteps[r] > d.learning_starts or loop.config.demo_updates_in_warmup
            ):
                due[r] = loop.demo_updates_due(1)
        for j in range(int(due.max(initial=0))):
            movers = np.flatnonzero(due > j)
            self._update(movers, self._demo_batch(movers))
        for r in np.flatnonzero(due):
            loop = self.loops[r]
            assert loop is not None
            loop.count_demo_updates(int(due[r]))
        # line 17 (and lines 4-8 of the next episode)
        for r, info in ended:
            loop = self.loops[r]
            if loop is not None:
                rec = loop.flush(self.learners[r], int(self.timesteps[r]))
                assert rec is not None
            else:
                success = info.get("is_success")
                rec = EpisodeRecord(
                    episode=len(self.episodes[r]) + 1,
                    reward=float(self._ep_return[r]),
                    length=int(self._ep_length[r]),
                    success=None if success is None else bool(success),
                    timesteps=int(self.timesteps[r]),
                    requested=False,
                    taught=False,
                    n_demo=0,
                    demo_transitions=0,
                    estimator_loss=math.nan,
                    estimator_score=math.nan,
                    demo_accuracy=None,
                )
            self.episodes[r].append(rec)
            self._ep_return[r], self._ep_length[r] = 0.0, 0
            if on_episode is not None:
                on_episode(int(r), rec)

    def run_params(self, r: int) -> list[torch.Tensor]:
        """Run r's Q-network weights and biases (``[in, out]`` and ``[1, out]`` per layer)."""
        return [p[r].clone() for p in self.params]


def huber_grads(
    params: Sequence[torch.Tensor],
    obs: torch.Tensor,
    actions: torch.Tensor,
    backup: torch.Tensor,
    activation: str = "tanh",
) -> list[torch.Tensor]:
    """Gradients of each run's mean Huber loss of Q(s, a) against ``backup``, by hand.

    The MLP's backward pass written out (what autograd computes, tested against it), so that
    an update is a few batched matrix products and no graph.

    Args:
        params: per layer a weight ``[S, in, out]`` and a bias ``[S, 1, out]``.
        obs: ``[S, B, obs_dim]``.
        actions: ``[S, B]`` int64.
        backup: the targets ``[S, B]``.
        activation: of the hidden layers, ``"tanh"`` or ``"relu"``.

    Returns:
        The gradient of each entry of ``params``, same shapes.
    """
    n_layers = len(params) // 2
    hs = [obs]  # the input of each layer
    h = obs
    for i in range(n_layers):
        h = torch.baddbmm(params[2 * i + 1], h, params[2 * i])
        if i < n_layers - 1:
            h = torch.tanh(h) if activation == "tanh" else torch.relu(h)
            hs.append(h)
    a = actions[..., None]
    q = h.gather(2, a)
    # d/dq of mean(smooth_l1(q - backup)) with beta = 1: the error clipped to [-1, 1], / B
    dq = (q - backup[..., None]).clamp_(-1.0, 1.0).div_(obs.shape[1])
    dz = torch.zeros_like(h).scatter_(2, a, dq)
    grads: list[torch.Tensor] = [torch.empty(0)] * len(params)
    for i in reversed(range(n_layers)):
        x = hs[i]
        grads[2 * i] = torch.bmm(x.transpose(1, 2), dz)
        grads[2 * i + 1] = dz.sum(dim=1, keepdim=True)
        if i > 0:
            dx = torch.bmm(dz, params[2 * i].transpose(1, 2))
            dz = dx.mul_(1.0 - x * x) if activation == "tanh" else dx.mul_(x > 0)
    return grads


def _adam(
    params: list[torch.Tensor],
    grads: list[torch.Tensor],
    m: list[torch.Tensor],
    v: list[torch.Tensor],
    steps: list[torch.Tensor],
    lr: float,
) -> None:
    """Adam on tensors updated in place, each with its own step count (already incremented).

    ``params[i]``, ``grads[i]``, ``m[i]``, ``v[i]``: one tensor each (a whole layer of every
    run, or one run's slice of a layer); ``steps[i]``: its update count, 0-d. PyTorch's fused
    kernel, elementwise: a run's numbers do not depend on how the tensors are grouped.
    """
    b1, b2 = ADAM_BETAS
    fused = getattr(torch, "_fused_adam_", None)
    if fused is not None and params[0].device.type == "cpu":
        fused(
            params,
            grads,
            m,
            v,
            [],
            steps,
            lr=lr,
            beta1=b1,
            beta2=b2,
            weight_decay=0.0,
            eps=ADAM_EPS,
            amsgrad=False,
            maximize=False,
        )
        return
    for p, g, mk, vk, n in zip(params, grads, m, v, steps, strict=True):  # pragma: no cover
        mk.mul_(b1).add_(g, alpha=1.0 - b1)
        vk.mul_(b2).addcmul_(g, g, value=1.0 - b2)
        denom = (vk.sqrt() / math.sqrt(1.0 - b2 ** float(n))).add_(ADAM_EPS)
        p.sub_(lr / (1.0 - b1 ** float(n)) * mk / denom)


def _slices(tensors: Sequence[torch.Tensor]) -> list[list[torch.Tensor]]:
    """Per tensor, the view of each run's slice (``t[r]``)."""
    return [list(t.unbind(0)) for t in tensors]


def _init_params(sizes: Sequence[int], seeds: Sequence[int], dtype: torch.dtype) -> list[Any]:
    """Per run, ``torch.nn.Linear``'s initial distribution: U(-1/sqrt(in), 1/sqrt(in)).

    Weights ``[R, in, out]`` and biases ``[R, 1, out]``, drawn from each run's own generator.
    """
    out: list[torch.Tensor] = []
    gens = [torch.Generator().manual_seed(int(s)) for s in seeds]
    for fan_in, fan_out in itertools.pairwise(sizes):
        bound = 1.0 / math.sqrt(fan_in)
        w = [(torch.rand(fan_in, fan_out, generator=g, dtype=torch.float64) * 2 - 1) for g in gens]
        b = [(torch.rand(1, fan_out, generator=g, dtype=torch.float64) * 2 - 1) for g in gens]
        out.append((torch.stack(w) * bound).to(dtype))
        out.append((torch.stack(b) * bound).to(dtype))
    return out


__all__ = ["DQNParams", "FastDQN", "RunSpec", "huber_grads"]
