"""The hacksaw environment (paper IV-B): spaces, seeding, actions, reward, kerf, teaching, LATR."""

from __future__ import annotations

import dataclasses

import gymnasium as gym
import numpy as np
import pytest
import torch
from gymnasium.error import ResetNeeded

from latr.core.teacher import Demonstration
from latr.envs import HACKSAW_ID
from latr.envs.tools import hacksaw_data as hd
from latr.envs.tools.hacksaw import (
    HacksawConfig,
    HacksawEnv,
    HacksawError,
    HacksawMotion,
    OracleConfig,
    stroke_plan,
)
from latr.learners.sb3 import LATRDQN, LATRConfig, learn_episodes
from latr.sound.audio import SAMPLE_RATE
from latr.sound.spectrogram import frame_windows

KEEP = 12  # action (0, 0): keep both targets


@pytest.fixture(scope="module")
def env() -> HacksawEnv:
    """The oracle judge: these tests check the physics (the classifier's own test is below)."""
    return HacksawEnv(HacksawConfig(reward="oracle"))


def rollout(env: HacksawEnv, actions, seed: int):
    obs, _ = env.reset(seed=seed)
    return play(env, actions, obs)


def play(env: HacksawEnv, actions, obs=None):
    out = [] if obs is None else [obs]
    rewards, infos = [], []
    for a in actions:
        obs, r, terminated, truncated, info = env.step(a)
        out.append(obs)
        rewards.append(r)
        infos.append(info)
        if terminated or truncated:
            break
    return np.array(out), np.array(rewards), infos


def raise_then_keep(n_up: int, total: int = 80) -> list[int]:
    """+1 N on both hands for ``n_up`` frames (action 0), then keep."""
    return [0] * n_up + [KEEP] * (total - n_up)


# ------------------------------------------------------------------ registration, checker
def test_check_env_passes_and_is_registered(registered) -> None:
    registered(HACKSAW_ID, HacksawEnv, HacksawConfig(n_frames=3))
    assert not HacksawConfig().stroke_end_terminal  # sawing goes on: a stroke's end truncates
    registered(HACKSAW_ID, HacksawEnv, HacksawConfig(n_frames=3, stroke_end_terminal=True))


def test_the_motion_is_generated_once_and_closes_the_stroke(env: HacksawEnv) -> None:
    hits = stroke_plan.cache_info().hits
    other = HacksawEnv(HacksawConfig(n_frames=5))
    assert other.plan is env.plan and stroke_plan.cache_info().hits == hits + 1
    plan = env.plan
    assert plan.qpos.shape[0] == 41 and plan.dt == pytest.approx(0.04)
    assert env.sim.plan_frames == 80  # 1.6 s = 80 frames of 20 ms
    np.testing.assert_allclose(plan.tool_pose[0], plan.tool_pose[-1])  # one full reciprocation
    assert np.ptp(plan.tool_pose[:, 0]) == pytest.approx(0.10, abs=2e-3)  # 10 cm push
    assert not plan.qpos.flags.writeable  # shared between environments


@pytest.mark.parametrize(
    ("change", "words"),
    [
        ({"reward": "ears"}, r"valid: \('oracle', 'classifier'\)"),
        ({"force_component": "lateral"}, r"valid: \('press', 'push'\)"),
        ({"target_limits": (5.0, 1.0)}, "low < high"),
        ({"n_frames": 0}, "n_frames"),
    ],
)
def test_bad_config_names_the_valid_options(change: dict, words: str) -> None:
    with pytest.raises(HacksawError, match=words):
        HacksawConfig(**change)
    with pytest.raises(HacksawError, match="chip_band"):
        OracleConfig(chip_band=(2e-5, 1e-5))


# ------------------------------------------------------------------ seeding
def test_seeded_episodes_are_identical_and_seeds_differ(env: HacksawEnv) -> None:
    rng = np.random.default_rng(5)
    actions = list(rng.integers(0, 25, size=30))
    obs_a, rew_a, info_a = rollout(env, actions, seed=3)
    audio_a, pre_a = env.recording()
    other = HacksawEnv(env.config)
    obs_b, rew_b, info_b = rollout(other, actions, seed=3)
    audio_b, pre_b = other.recording()
    np.testing.assert_array_equal(obs_a, obs_b)
    np.testing.assert_array_equal(rew_a, rew_b)
    np.testing.assert_array_equal(audio_a, audio_b)
    assert pre_a == pre_b == 1248  # 39 ticks of pre-roll: 78 ms
    assert audio_a.size == pre_a + 30 * 320 and audio_a.dtype == np.float32
    assert [i["judged"] for i in info_a] == [i["judged"] for i in info_b]
    rollout(env, actions, seed=4)
    audio_c, _ = env.recording()
    assert not np.array_equal(audio_a, audio_c)  # another recording: synthesiser and noise


# ------------------------------------------------------------------ observation layout
def test_state_is_five_features_of_the_last_four_frames(env: HacksawEnv) -> None:
    obs, _, infos = rollout(env, raise_then_keep(8), seed=0)
    assert obs.shape == (81, 20) and obs.dtype == np.float32
    assert env.observation_space.shape == (20,)
    first = obs[0].reshape(4, 5)
    assert np.all(first == first[0])  # at rest, repeated four times
    for t in range(1, 81):  # oldest first: the window slides by one frame (5 features)
        np.testing.assert_array_equal(obs[t][:15], obs[t - 1][5:])
    frames = obs[1:, 15:]  # the newest frame's features, frames 1..80
    velocity = frames[:, 4]
    assert velocity[15:30].min() > 0.05 and velocity[55:70].max() < -0.05  # push, then pull
    assert np.abs(velocity).max() < 0.3
    # press reactions (features 1, 3) near the target once it settled (12 N from frame 8)
    assert np.all(np.abs(frames[20:35, [1, 3]] - 12.0) < 4.0)
    # the cutting resistance of the push acts against it on both hands (features 0, 2)
    assert frames[15:35, 0].max() < -5.0 and frames[15:35, 2].max() < -5.0
    assert infos[-1]["frame"] == 80


# ------------------------------------------------------------------ actions
def test_actions_change_the_press_target_and_are_clamped() -> None:
    env = HacksawEnv(HacksawConfig(n_frames=12, target_limits=(0.0, 6.0)))
    env.reset(seed=0)
    # F_def: 8 N over two hands
    np.testing.assert_allclose(env.target, [4.0, 4.0])
    expected = [
        (0, (5.0, 5.0)),  # (+1, +1)
        (5 * 1 + 3, (5.5, 4.5)),  # (+0.5, -0.5)
        (KEEP, (5.5, 4.5)),
        (5 * 4 + 2, (4.5, 4.5)),  # (-1, 0)
        (0, (5.5, 5.5)),
        (0, (6.0, 6.0)),  # clamped at the upper limit
    ]
    for action, target in expected:
        *_, info = env.step(action)
        np.testing.assert_allclose(info["target"], target, atol=1e-3)
        np.testing.assert_allclose(env.target, target, atol=1e-3)
    assert info["clamped"] and np.all(info["target"] == 6.0)
    for _ in range(6):
        *_, info = env.step(24)  # (-1, -1)
    np.testing.assert_array_equal(info["target"], (0.0, 0.0))  # the lower limit
    with pytest.raises(ResetNeeded):
        env.step(KEEP)
    env.reset(seed=0)
    for bad in (25, -1, 1.5, "0"):
        with pytest.raises(HacksawError, match=r"int in \[0, 25\)"):
            env.step(bad)  # type: ignore[arg-type]


# ------------------------------------------------------------------ reward and cutting
def test_expert_profile_cuts_and_scores_light_and_hard_do_not(env: HacksawEnv) -> None:
    # issue 8, item 10: the expert force profile yields a high reward and actually cuts;
    # pressing far too little or far too much yields a low reward and little cut
    rec = {k: hd.record_strokes(k, 2, seed=11, env=env) for k in ("expert", "light", "hard")}
    assert all(not r.falls and len(r.strokes) == 2 for r in rec.values())
    depth = {k: np.mean([s.depth_gain for s in r.strokes]) for k, r in rec.items()}
    good = {k: np.mean([s.oracle_reward for s in r.strokes]) for k, r in rec.items()}
    assert good["expert"] >= 45 and depth["expert"] > 0.8e-3
    assert good["light"] <= 8 and depth["light"] < 0.4 * depth["expert"]
    assert good["hard"] <= 25 and depth["hard"] < depth["expert"]
    hard = rec["hard"].strokes[0].regimes
    assert hard["binding"] + hard["stuck"] > 0.3  # stick-slip and binding
    assert rec["light"].strokes[0].regimes["skating"] > 0.4
    # far too hard: the stuck saw pushes the robot over, nothing is cut, no reward
    env.reset(seed=0)
    total, info = 0.0, {}
    for _ in range(80):
        _, r, terminated, truncated, info = env.step_target(np.array([30.0, 30.0]))
        total += r
        if terminated or truncated:
            break
    assert terminated and info["fell"] and info["stroke"]["frames"] < 40
    assert total <= 2 and info["stroke"]["depth_gain"] < 5e-5 and not info["is_success"]


def test_reward_terms_sum_to_the_reward_and_info_holds_the_ground_truth() -> None:
    env = HacksawEnv(HacksawConfig(fall_penalty=5.0, reward="oracle"))
    _, rewards, infos = rollout(env, raise_then_keep(8), seed=1)
    for r, info in zip(rewards, infos, strict=True):
        assert r == info["reward_judged"] + info["reward_fall"]
        assert info["judged"] == info["oracle"]  # reward="oracle"
        assert sum(info["regimes"].values()) == pytest.approx(1.0)
    end = infos[-1]
    stroke = end["stroke"]
    assert rewards.sum() == stroke["reward"] == stroke["judged"].sum() == stroke["oracle_reward"]
    assert stroke["judged"].shape == (80,) and stroke["judged"].dtype == bool
    assert end["is_success"] == (stroke["reward"] >= 40)
    assert stroke["depth_gain"] == pytest.approx(end["depth"]) and stroke["depth_gain"] > 5e-4
    assert np.all(np.diff([i["depth_gain"] for i in infos]) >= 0)  # the kerf only deepens
    assert 5e-6 < stroke["mean_chip"] < 2e-5
    # a fall: the frame scores 0 and carries the penalty
    env.reset(seed=0)
    for _ in range(80):
        _, r, terminated, _, info = env.step_target(np.array([30.0, 30.0]))
        assert r == info["reward_judged"] + info["reward_fall"]
        if terminated:
            break
    assert r == -5.0 and not info["judged"] and info["fall_reason"]


# ------------------------------------------------------------------ the wood
def test_keep_kerf_carries_the_cut_over_and_a_fresh_cut_starts_when_deep() -> None:
    env = HacksawEnv(HacksawConfig(keep_kerf=True, fresh_cut_depth=1.5e-3))
    depths = []
    for seed in range(3):
        _, info = env.reset(seed=seed)
        _, _, infos = play(env, raise_then_keep(8))
        ends = infos[-1]
        depths.append((info["depth"], info["fresh_cut"], ends["depth"], ends["depth_gain"]))
    (s0, f0, e0, g0), (s1, f1, e1, g1), (s2, f2, _, _) = depths
    assert s0 == 0.0 and not f0 and g0 > 5e-4
    assert s1 == pytest.approx(e0) and not f1 and e1 == pytest.approx(e0 + g1) and g1 > 5e-4
    assert e1 > 1.5e-3 and f2 and s2 == 0.0  # deeper than fresh_cut_depth: a new cut
    plain = HacksawEnv(HacksawConfig(n_frames=30))
    for seed in range(2):
        _, info = plain.reset(seed=seed)
        assert info["depth"] == 0.0  # keep_kerf=False: uncut wood at every reset
        assert play(plain, raise_then_keep(8, 30))[2][-1]["depth"] > 0


# ------------------------------------------------------------------ judges and windows
class LoudJudge:
    """Expert-like when the window's mean level is above a threshold; records what it saw."""

    def __init__(self, threshold_db: float) -> None:
        self.threshold = threshold_db
        self.seen: list[np.ndarray] = []

    def judge(self, windows: np.ndarray) -> np.ndarray:
        self.seen.append(windows.copy())
        return windows.mean(axis=(1, 2)) > self.threshold


def test_a_pluggable_judge_hears_causal_windows() -> None:
    judge = LoudJudge(-55.0)  # a quiet stuck start (-68 dB) vs cutting (-41 dB)
    env = HacksawEnv(HacksawConfig(reward="classifier", n_frames=40), judge=judge)
    _, rewards, infos = rollout(env, raise_then_keep(8, 40), seed=2)
    audio, pre = env.recording()
    seen = np.concatenate(judge.seen)
    assert seen.shape == (40, 64, 14)
    # frame i's window: the 97 ms of audio that end at the frame's end, nothing later
    whole = frame_windows(audio, SAMPLE_RATE, 40, causal=True, start=pre)
    np.testing.assert_allclose(seen, whole, atol=1e-4)
    assert np.array_equal(rewards, [float(j) for j in (seen.mean(axis=(1, 2)) > -55.0)])
    assert 0 < rewards.sum() < 40
    assert [i["judged"] for i in infos] == [bool(r) for r in rewards]
    assert "oracle" in infos[0]  # the ground truth is there whoever judges


def test_the_classifier_is_loaded_lazily_with_a_clear_error(tmp_path) -> None:
    env = HacksawEnv(HacksawConfig(reward="classifier", classifier_path=str(tmp_path / "none")))
    assert env.judge is None
    with pytest.raises(HacksawError, match="reward='oracle'"):
        env.reset(seed=0)

    class Spec:
        frame_dt, context = 0.02, 0.05
        spectrogram = HacksawConfig().spectrogram

    judge = LoudJudge(0.0)
    judge.frames = Spec()  # type: ignore[attr-defined]
    with pytest.raises(HacksawError, match="window_context"):
        HacksawEnv(HacksawConfig(reward="classifier"), judge=judge)


# ------------------------------------------------------------------ teaching
def test_a_teacher_pushing_on_the_forearms_raises_the_press_the_wrists_measure() -> None:
    env = HacksawEnv()

    def push(fz: float):
        return lambda k, state: np.array([[0.0, 0.0, fz], [0.0, 0.0, fz]]) * min(1.0, k / 10)

    free, taught = env.run_teaching(push(0.0), seed=0), env.run_teaching(push(-20.0), seed=0)
    assert free.states.shape == (81, 20) and taught.teacher_forces.shape == (80, 2, 3)
    np.testing.assert_allclose(taught.teacher_forces[40], [[0, 0, -20.0], [0, 0, -20.0]])
    assert taught.truncated[-1] and not taught.terminated.any()
    press_free = free.states[11:, [16, 18]].mean(axis=0)
    press_taught = taught.states[11:, [16, 18]].mean(axis=0)
    assert np.all(press_taught > press_free + 2.0)  # the wrist sensor sees robot + teacher
    assert taught.infos[-1]["stroke"]["depth_gain"] > free.infos[-1]["stroke"]["depth_gain"]
    with pytest.raises(ResetNeeded):
        env.step(KEEP)  # the teaching was an episode: reset before learning again
    # with the soft learning admittance the controller cancels the push (docstring's figure)
    soft = HacksawEnv(HacksawConfig(teach_controller=None))
    low, high = soft.run_teaching(push(0.0), seed=0), soft.run_teaching(push(-20.0), seed=0)
    rise = high.states[11:, [16, 18]].mean(axis=0) - low.states[11:, [16, 18]].mean(axis=0)
    assert np.all((rise > 0) & (rise < 1.0))


class ForearmTeacher:
    """A stand-in kinesthetic teacher: pushes 20 N down on each forearm (paper IV-B-2)."""

    def __init__(self) -> None:
        self.env = HacksawEnv()
        self.observation_space = self.env.observation_space
        self.action_space = self.env.action_space
        self.calls = 0

    def demonstrate(self, rng: np.random.Generator) -> Demonstration:
        self.calls += 1
        force = np.array([[0.0, 0.0, -20.0], [0.0, 0.0, -20.0]])
        run = self.env.run_teaching(lambda k, s: force, seed=int(rng.integers(2**31)))
        return Demonstration(
            obs=run.states[:-1],
            next_obs=run.states[1:],
            rewards=run.rewards,
            terminated=run.terminated,
            truncated=run.truncated,
            source="forearm push",
        )


def test_latr_dqn_runs_hacksaw_episodes_with_a_teaching() -> None:
    torch.set_num_threads(1)
    teacher = ForearmTeacher()
    # checkTeaching needs 2k + 1 = 3 finished episodes: the request comes at e = 4
    cfg = LATRConfig(window=1, interval=4, improve_threshold=float("inf"), n_demo_ini=2.0)
    model = LATRDQN(
        "MlpPolicy",
        gym.make(HACKSAW_ID),
        latr_config=cfg,
        teacher=teacher,
        policy_kwargs=dict(net_arch=[32, 32], activation_fn=torch.nn.Tanh),
        gamma=0.95,
        exploration_initial_eps=0.2,
        exploration_final_eps=0.2,
        learning_starts=40,
        batch_size=16,
        buffer_size=1000,
        target_update_interval=100,
        seed=0,
        verbose=0,
    )
    learn_episodes(model, 4)
    history = model.latr.history
    assert [h.episode for h in history] == [1, 2, 3, 4]
    assert all(0 <= h.reward <= 80 for h in history)
    assert [ep["r"] for ep in model.ep_info_buffer] == [h.reward for h in history]
    assert sum(ep["l"] for ep in model.ep_info_buffer) == model.num_timesteps > 3
    assert [h.requested for h in history] == [False, False, False, True]
    assert teacher.calls == 1 and model.latr.n_taught == 1
    assert len(model.latr.demo_buffer) == 80


# ------------------------------------------------------------------ scripted strokes
def test_recorded_strokes_have_audio_labels_and_report_falls(monkeypatch, env) -> None:
    rec = hd.record_strokes("expert", 1, seed=0, env=env)
    (stroke,) = rec.strokes
    assert stroke.label == 1 and stroke.kind == "expert" and not stroke.fell
    assert stroke.audio.dtype == np.float32 and stroke.audio.shape == (80 * 320,)
    assert stroke.pre_roll.shape == (1248,) and stroke.press.shape == (80, 2)
    assert np.all((stroke.press > 9.0) & (stroke.press < 15.0))
    data = hd.to_dataset(rec.strokes)
    assert data.labels.tolist() == [1] and data.kinds == ("expert",)
    assert data.starts is not None and data.starts.tolist() == [1248]  # the pre-roll is kept
    np.testing.assert_array_equal(data.audio[0][1248:], stroke.audio)
    monkeypatch.setitem(hd.KINDS, "crush", hd.StrokeKind((30.0, 30.0), 0))
    crushed = hd.record_strokes("crush", 1, seed=0, env=env)
    assert crushed.strokes == () and len(crushed.falls) == 1
    assert crushed.falls[0].fell and crushed.falls[0].fall_reason
    with pytest.raises(HacksawError, match="fall"):
        hd.to_dataset(crushed.falls)
    with pytest.raises(HacksawError, match=r"valid kinds: \['expert', 'light'"):
        hd.record_strokes("sloppy", 1, seed=0, env=env)


def test_press_profiles_follow_their_kind() -> None:
    rng = np.random.default_rng(0)
    for name, kind in hd.KINDS.items():
        p = hd.press_profile(kind, rng, 80, 0.02)
        assert p.shape == (80, 2) and np.all(p >= 0)
        mean = p.sum(axis=1).mean() / 2
        assert kind.press[0] * 0.8 <= mean <= kind.press[1] * 1.2, name
    uneven = hd.press_profile(hd.KINDS["uneven"], rng, 80, 0.02)
    diff = uneven[:, 0] - uneven[:, 1]
    assert np.abs(diff).max() > 6.0 and diff.min() < 0 < diff.max()  # the heavy side changes


def test_frame_costs_are_measured(env: HacksawEnv) -> None:
    rollout(env, [KEEP] * 5, seed=0)
    costs = env.frame_costs()
    parts = ("physics_control_ms", "cutting_ms", "synthesis_ms", "window_ms", "judge_ms")
    assert all(costs[k] > 0 for k in parts) and costs["frames"] >= 5
    assert costs["total_ms"] == pytest.approx(sum(costs[k] for k in parts))


def test_push_component_can_be_the_learned_one() -> None:
    config = HacksawConfig(n_frames=20, target_limits=(-40.0, 40.0))
    env = HacksawEnv(dataclasses.replace(config, force_component="push"))
    env.reset(seed=0)
    for _ in range(20):
        *_, info = env.step(0)
    # F_def's push part (-6 sin(2 pi t / 1.6) N per hand) plus the actions' +20 N
    t = 19.5 * 0.02
    np.testing.assert_allclose(info["target"], -6.0 * np.sin(2 * np.pi * t / 1.6) + 20.0, atol=0.3)


@pytest.mark.parametrize("cls", [HacksawConfig, HacksawMotion, OracleConfig, hd.StrokeKind])
def test_every_config_field_has_a_docstring(cls, fields_documented) -> None:
    fields_documented(cls)


def test_the_shipped_classifier_rewards_expert_sawing_over_light_and_hard() -> None:
    # issue 8, item 10 with the paper's reward: the package's sound classifier, not the oracle.
    # Measured (seed 11, environment seeds 1 and 2): expert 46/46 frames judged expert-like
    # (55/56 cut well by the oracle), light 6/3 (0/1), hard 39/42 (8/10): hard sawing is
    # told from expert sawing only weakly (docs/results/hacksaw/README.md).
    env = HacksawEnv(HacksawConfig(reward="classifier"))
    rng = np.random.default_rng(11)
    reward, cut = {}, {}
    for kind in ("expert", "light", "hard"):
        outs = [
            hd.play_stroke(env, hd.press_profile(hd.KINDS[kind], rng, 80, 0.02), seed=s)
            for s in (1, 2)
        ]
        assert not any(o["fell"] for o in outs)
        reward[kind] = np.mean([o["reward"] for o in outs])
        cut[kind] = np.mean([o["depth_gain"] for o in outs])
    assert reward["expert"] >= 40 and cut["expert"] > 0.8e-3
    assert reward["light"] <= 12 and cut["light"] < 0.4 * cut["expert"]
    assert reward["hard"] < reward["expert"]
    # deterministic for a seed
    runs = [
        hd.play_stroke(
            env, hd.press_profile(hd.KINDS["expert"], np.random.default_rng(3), 80, 0.02), seed=1
        )
        for _ in range(2)
    ]
    assert np.array_equal(runs[0]["judged"], runs[1]["judged"])
    assert np.array_equal(runs[0]["audio"], runs[1]["audio"])


def test_a_deep_cut_gets_a_lowered_motion_and_still_cuts() -> None:
    """The offline motion again, 25 mm lower, for a kerf 25 mm deep (``replan``)."""
    from latr.envs.tools.hacksaw import stroke_plan

    env = HacksawEnv(HacksawConfig(reward="oracle", keep_kerf=True, n_frames=40))
    plan = stroke_plan(env.config.stroke, "workbench", (0.0, 0.0, -0.025))
    np.testing.assert_allclose(plan.tool_pose[0, :3], env.plan.tool_pose[0, :3] - (0, 0, 0.025))
    env.reset(seed=0)
    with pytest.raises(HacksawError, match="between episodes"):
        env.replan(plan)
    play(env, [KEEP] * 40)  # the episode's end: now it may
    env.saw.profile[:] = 0.025
    env.replan(plan)
    env.reset(seed=0)
    assert env.sim.data.site_xpos[env.sim.model.site("tool_edge").id][2] < 0.795 - 0.02
    _, _, infos = play(env, [0] * 10 + [KEEP] * 30)
    assert not infos[-1]["fell"] and infos[-1]["depth_gain"] > 0.0
