"""The kanna environment (paper IV-C): spaces, seeding, actions, the expert's verdict, teaching."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from gymnasium.error import ResetNeeded

from latr.envs import KANNA_ID
from latr.envs.tools.kanna import (
    ExpertConfig,
    KannaConfig,
    KannaEnv,
    KannaError,
    KannaMotion,
    expert_verdict,
    stroke_plan,
)
from latr.robot.processes.planer import PlanerConfig, PlanerSummary
from latr.robot.sim import SimConfig

KEEP = 12  # action (0, 0): keep both targets
EXPERT = (10.0, 20.0)
"""Press per hand (right at the tail, left near the head) [N] that planes well."""


@pytest.fixture(scope="module")
def env() -> KannaEnv:
    return KannaEnv()


def press(env: KannaEnv, target: tuple[float, float], seed: int = 0):
    """One stroke at constant press targets; returns (rewards, last info)."""
    env.reset(seed=seed)
    rewards = []
    while True:
        _, r, terminated, truncated, info = env.step_target(np.array(target))
        rewards.append(r)
        if terminated or truncated:
            return np.array(rewards), info


# ------------------------------------------------------------------ registration, checker
def test_check_env_passes_and_is_registered(registered) -> None:
    ends = registered(KANNA_ID, KannaEnv, KannaConfig(n_frames=3))
    assert ends[0][0] == ends[1][0] == 0.0 and ends[2][0] in (1.0, -1.0)
    # a pull ends terminated (nothing to bootstrap from); truncated where asked
    assert KannaConfig().stroke_end_terminal
    truncating = registered(KANNA_ID, KannaEnv, KannaConfig(n_frames=3, stroke_end_terminal=False))
    assert truncating[2][0] in (1.0, -1.0)


def test_the_motion_is_one_level_pull_generated_once(env: KannaEnv) -> None:
    hits = stroke_plan.cache_info().hits
    KannaEnv()
    assert stroke_plan.cache_info().hits == hits + 1
    plan = env.plan
    travel = plan.tool_pose[0, :3] - plan.tool_pose[-1, :3]
    assert travel[0] == pytest.approx(0.12, abs=1e-3)  # 12 cm towards the body (-x)
    assert np.allclose(plan.tool_pose[:, 2], PlanerConfig().board_top)  # the sole on the edge
    assert np.allclose(plan.tool_pose[:, 4:6], 0.0)  # level: yaw only
    assert np.allclose(plan.f_def[:, :, 2], 4.0)  # F_def press 4 N per hand, all the pull
    assert plan.qpos.shape[0] == 31 and plan.dt == pytest.approx(0.04)


@pytest.mark.parametrize(
    ("make", "words"),
    [
        (lambda: KannaConfig(n_frames=0), "n_frames"),
        (lambda: KannaConfig(stroke_end_terminal=1), "stroke_end_terminal"),  # type: ignore[arg-type]
        (lambda: KannaConfig(target_limits=(5.0, 1.0)), "target_limits"),
        (lambda: KannaConfig(reward_success=-1.0), "reward_success"),
        (lambda: KannaConfig(sim=SimConfig()), "'planer' scene"),
        (lambda: KannaConfig(action_steps=(float("nan"),)), "action_steps"),
        (lambda: ExpertConfig(thickness_band=(50e-6, 10e-6)), "thickness_band"),
        (lambda: ExpertConfig(max_skip_share=1.5), "max_skip_share"),
        (lambda: KannaMotion(duration=0.0), "duration"),
        (lambda: KannaMotion(n_samples=2), "n_samples"),
    ],
)
def test_bad_config_gives_a_clear_error(make, words: str) -> None:
    with pytest.raises(KannaError) as err:
        make()
    assert words in str(err.value)


@pytest.mark.parametrize("cls", [KannaConfig, KannaMotion, ExpertConfig])
def test_every_config_field_has_a_docstring(cls, fields_documented) -> None:
    fields_documented(cls)


# ------------------------------------------------------------------ episodes
def test_seeded_episodes_are_identical(env: KannaEnv) -> None:
    actions = np.random.default_rng(3).integers(0, 25, size=60)

    def run() -> tuple[np.ndarray, float]:
        obs, _ = env.reset(seed=5)
        states = [obs]
        for a in actions:
            obs, r, term, trunc, _ = env.step(int(a))
            states.append(obs)
            if term or trunc:
                return np.array(states), r
        raise AssertionError("the stroke did not end")

    (s1, r1), (s2, r2) = run(), run()
    np.testing.assert_array_equal(s1, s2)
    assert r1 == r2 and s1.shape == (61, 20) and s1.dtype == np.float32


def test_actions_change_the_press_targets_and_are_clamped(env: KannaEnv) -> None:
    env.reset(seed=0)
    _, _, _, _, info = env.step(0)  # +1 N on both hands
    np.testing.assert_allclose(info["target"], [5.0, 5.0])
    _, _, _, _, info = env.step(5 * 2 + 4)  # right keeps, left -1 N
    np.testing.assert_allclose(info["target"], [5.0, 4.0])
    np.testing.assert_allclose(env.target, [5.0, 4.0])
    _, _, _, _, info = env.step_target(np.array([-3.0, 55.0]))
    np.testing.assert_allclose(info["target"], [0.0, 40.0])
    assert info["clamped"]
    for bad in (25, -1, 1.5, True):
        with pytest.raises(KannaError, match=r"action must be an int in \[0, 25\)"):
            env.step(bad)
    with pytest.raises(KannaError, match="2 finite forces"):
        env.step_target(np.array([1.0]))


def test_expert_press_succeeds_and_far_too_little_or_much_fails(env: KannaEnv) -> None:
    rewards, info = press(env, EXPERT)
    assert rewards[-1] == 1.0 and np.all(rewards[:-1] == 0.0) and rewards.size == 60
    assert info["is_success"] and info["failures"] == ()
    stroke = info["stroke"]
    assert stroke["shaving_length"] > 0.08 and stroke["skip_share"] < 0.05
    assert 30e-6 < stroke["mean_thickness"] < 45e-6 and not stroke["dug_in"]
    planed = stroke["surface"] < PlanerConfig().board_top - 20e-6
    assert 12 <= planed.sum() <= 25  # 5 mm bins: about 9 cm of the edge planed
    assert stroke["removed_volume"] == pytest.approx(env.kanna.removed_volume)
    # far too little press: the pull lifts the head, the blade skips
    rewards, info = press(env, (2.0, 2.0))
    assert rewards[-1] == -1.0 and "skip" in info["failures"]
    assert info["stroke"]["skip_share"] > 0.4
    # an even press skips too: the head must be pressed more than the tail
    assert "skip" in press(env, (10.0, 10.0))[1]["failures"]
    # far too much press: friction and chip stall the pull, it shaves too little
    rewards, info = press(env, (40.0, 40.0))
    assert rewards[-1] == -1.0 and "short" in info["failures"]
    assert info["stroke"]["pulled_length"] < 0.07


def test_reward_terms_and_info(env: KannaEnv) -> None:
    env.reset(seed=0)
    total = 0.0
    while True:
        _, r, term, trunc, info = env.step(KEEP)
        assert r == info["reward_verdict"]
        assert set(info["regimes"]) == {
            "no_contact",
            "stalled",
            "skipping",
            "shaving",
            "digging",
            "tear_out",
        }
        total += r
        if term or trunc:
            break
    assert total == -1.0  # F_def's light 4 N per hand skips
    assert not info["is_success"] and "skip" in info["failures"]
    for key in ("shaving_length", "mean_thickness", "dug_in", "skip_share", "surface"):
        assert key in info["stroke"]
    with pytest.raises(ResetNeeded):
        env.step(KEEP)


def test_against_the_grain_the_blade_tears_unless_set_finer() -> None:
    against = PlanerConfig(grain="against")
    rewards, info = press(KannaEnv(KannaConfig(planer=against)), EXPERT)
    assert rewards[-1] == -1.0 and info["failures"] == ("tear",)
    fine = dataclasses.replace(against, protrusion=20e-6)
    rewards, info = press(KannaEnv(KannaConfig(planer=fine)), EXPERT)
    assert rewards[-1] == 1.0, info["failures"]


def test_the_verdict_names_each_missed_criterion() -> None:
    good = PlanerSummary(0.09, 0.09, 35e-6, 45e-6, 0.0, 0.0, 0.0, False, 0.09, 0.0, np.zeros(6))
    expert = ExpertConfig()
    assert expert_verdict(good, expert, 0.12) == (True, ())
    bad = good._replace(shaving_length=0.05, mean_thickness=80e-6, dig_share=0.1, dug_in=True)
    assert expert_verdict(bad, expert, 0.12, fell=True).failures == (
        "fell",
        "short",
        "thick",
        "dig",
    )


def test_teaching_pushes_on_the_forearms(env: KannaEnv) -> None:
    assert env.config.teacher_bodies == ("rarm_link3", "larm_link3")

    def push(left_down: float):
        force = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, -left_down]])
        return lambda k, state: force * min(1.0, k / 10)

    free, taught = env.run_teaching(push(0.0), seed=0), env.run_teaching(push(100.0), seed=0)
    assert free.states.shape == (61, 20) and taught.teacher_forces.shape == (60, 2, 3)
    np.testing.assert_allclose(taught.teacher_forces[30], [[0, 0, 0], [0, 0, -100.0]])
    assert taught.terminated[-1] and not taught.truncated.any()  # a pull is a whole task
    assert free.rewards[-1] == -1.0  # F_def alone skips
    left_free, left_taught = free.states[11:, 18].mean(), taught.states[11:, 18].mean()
    assert left_taught > left_free + 8.0  # the wrist sensor sees robot + teacher
    assert taught.rewards[-1] == 1.0  # pressing the head down makes the stroke
    with pytest.raises(ResetNeeded):
        env.step(KEEP)
    with pytest.raises(KannaError, match=r"finite \[2, 3\]"):
        env.run_teaching(lambda k, s: np.zeros(3), seed=0)


def test_a_push_on_the_upper_arm_barely_reaches_the_wrist() -> None:
    env = KannaEnv(KannaConfig(teacher_bodies=("rarm_link2", "larm_link2")))
    down = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, -40.0]])
    free = env.run_teaching(lambda k, s: 0.0 * down, seed=0)
    pushed = env.run_teaching(lambda k, s: down * min(1.0, k / 10), seed=0)
    assert abs(pushed.states[11:, 18].mean() - free.states[11:, 18].mean()) < 1.0


def test_frame_costs_are_measured(env: KannaEnv) -> None:
    env.reset_frame_costs()
    press(env, EXPERT)
    costs = env.frame_costs()
    assert costs["frames"] == 60
    assert 0 < costs["planer_ms"] < costs["total_ms"] < 100


def test_a_board_placed_elsewhere_gets_its_own_motion() -> None:
    board = dataclasses.replace(PlanerConfig(), board_center=(0.39, 0.0, 0.7725), fit_scene=True)
    env = KannaEnv(KannaConfig(planer=board))
    default = stroke_plan(env.config.stroke, "planer")
    moved = stroke_plan(env.config.stroke, "planer", None, (0.05, 0.0))
    np.testing.assert_allclose(moved.tool_pose[:, :3], default.tool_pose[:, :3] + (0.05, 0, 0))
    env.replan(moved)
    env.reset(seed=0)
    assert env.sim.data.site_xpos[env.sim.model.site("tool_edge").id][0] > 0.43
    _, info = press(env, EXPERT)
    assert not info["fell"] and info["stroke"]["shaving_length"] > 0.05


def test_observe_plan_appends_the_target_offsets_and_the_phase() -> None:
    from gymnasium.utils.env_checker import check_env

    env = KannaEnv(KannaConfig(n_frames=4, observe_plan=True))
    check_env(env, skip_render_check=True)
    obs, _ = env.reset(seed=0)
    assert obs.shape == (23,) and env.observation_space.shape == (23,)
    np.testing.assert_array_equal(obs[20:], [0.0, 0.0, 0.0])
    obs, *_ = env.step(0)  # +1 N on both hands
    obs, *_ = env.step(4)  # +1 right, -1 left
    np.testing.assert_allclose(obs[20:], [2.0, 0.0, 0.5])
    assert env.observation_space.contains(obs)
    plain, _ = KannaEnv(KannaConfig(n_frames=4)).reset(seed=0)
    np.testing.assert_array_equal(
        plain, KannaEnv(KannaConfig(n_frames=4, observe_plan=True)).reset(seed=0)[0][:20]
    )


def test_observe_plan_while_teaching_reads_the_measured_press_less_f_def() -> None:
    env = KannaEnv(KannaConfig(n_frames=12, observe_plan=True))
    down = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, -80.0]])
    free = env.run_teaching(lambda k, s: 0.0 * down, seed=0)
    pushed = env.run_teaching(lambda k, s: down, seed=0)
    np.testing.assert_array_equal(pushed.states[0, 20:], [0.0, 0.0, 0.0])
    # the newest frame's press (features 16 and 18) less F_def's press, per hand
    fdef = pushed.states[1:, [16, 18]] - pushed.states[1:, 20:22]
    np.testing.assert_allclose(fdef, free.states[1:, [16, 18]] - free.states[1:, 20:22], atol=1e-4)
    assert pushed.states[-1, 21] > free.states[-1, 21] + 5.0  # the person's press shows
    np.testing.assert_allclose(pushed.states[1:, 22], np.arange(1, 13) / 12, rtol=1e-6)
