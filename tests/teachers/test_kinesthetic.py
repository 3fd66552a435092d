"""The simulated person who teaches the hacksaw by pushing on the forearms (paper IV-B-2)."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
import torch

from latr.core.teacher import Teacher, TeachingError
from latr.envs import HACKSAW_ID
from latr.envs.tools.hacksaw import HacksawConfig, HacksawEnv
from latr.learners.sb3 import LATRDQN, LATRConfig, learn_episodes
from latr.teachers.kinesthetic import (
    PRESS_FEATURES,
    KinestheticTeacher,
    PersonModel,
    hidden_actions,
)

STEPS = (1.0, 0.5, 0.0, -0.5, -1.0)
STEADY = PersonModel(lapse_probability=0.0)


@pytest.fixture(scope="module")
def teacher() -> KinestheticTeacher:
    return KinestheticTeacher(person=STEADY)


@pytest.fixture(scope="module")
def demo(teacher):
    d = teacher.demonstrate(np.random.default_rng(0))
    assert d is not None, teacher.records[-1]
    return d


# ------------------------------------------------------------------ hidden actions
def test_hidden_actions_round_the_press_changes_to_the_grid_with_carry() -> None:
    press = np.array([[5.0, 5.0], [5.2, 6.4], [5.4, 6.0], [7.0, 6.0], [7.0, 6.0]])
    # right: +0.2 -> keep (T 5), +0.4 -> +0.5 (T 5.5), +1.5 -> +1 (T 6.5), +0.5 (T 7)
    # left: +1.4 -> +1 (T 6), then keep; a = 5 i_right + i_left
    np.testing.assert_array_equal(hidden_actions(press, STEPS), [10, 7, 2, 7])
    # a tie goes to the step nearer zero: +0.25 -> keep, -0.75 -> -0.5
    np.testing.assert_array_equal(hidden_actions(np.array([[0, 0], [0.25, -0.75]]), STEPS), [13])
    # the tracking target is clamped like the learner's: from 0 N, +0.5 N is +0.5, not +1
    clamped = hidden_actions(np.array([[0.5, 0.5], [-1.0, -1.0], [0.5, 0.5]]), STEPS, (0, 40))
    free = hidden_actions(np.array([[0.5, 0.5], [-1.0, -1.0], [0.5, 0.5]]), STEPS)
    np.testing.assert_array_equal(clamped, [24, 6])
    np.testing.assert_array_equal(free, [24, 0])
    with pytest.raises(TeachingError, match=r"\[T \+ 1, 2\]"):
        hidden_actions(np.zeros((5, 3)), STEPS)


# ------------------------------------------------------------------ demonstrations
def test_a_teaching_has_the_env_shapes_and_raises_the_press(teacher, demo) -> None:
    env = teacher.env
    assert isinstance(teacher, Teacher)
    assert teacher.observation_space == env.observation_space
    assert demo.obs.shape == demo.next_obs.shape == (80, 20) and demo.obs.dtype == np.float32
    np.testing.assert_array_equal(demo.next_obs[:-1], demo.obs[1:])
    assert demo.rewards.shape == (80,) and 0 <= demo.episode_return <= 80
    assert demo.truncated[-1] and not demo.truncated[:-1].any() and not demo.terminated.any()
    demo.check_space(env.observation_space)
    # the hidden actions are actions of the learner's space
    assert demo.hidden_actions is not None and demo.hidden_actions.shape == (80,)
    assert demo.hidden_actions.dtype == np.int64
    assert all(env.action_space.contains(a) for a in demo.hidden_actions)
    # the person pushed: the wrists measure the resultant, well above F_def's stroke alone
    rec = teacher.records[-1]
    assert rec.outcome == "stored" and 15.0 < np.mean(rec.push) < 45.0
    press = demo.next_obs[20:, list(PRESS_FEATURES)]
    assert 9.5 < press.mean() < 14.0 and demo.info["press"] == pytest.approx(
        np.mean(rec.press), abs=1e-3
    )
    assert demo.info["depth_gain"] >= STEADY.min_depth
    assert demo.info["good_frames"] >= STEADY.min_good_frames
    assert 0.15 <= demo.info["delay_s"] <= 0.25
    # the actions' target follows the realised press (within the grid's half step, on average)
    steps = np.array(STEPS)
    i_right, i_left = np.divmod(demo.hidden_actions, 5)
    target = demo.obs[0, list(PRESS_FEATURES)] + np.cumsum(
        np.stack([steps[i_right], steps[i_left]], axis=1), axis=0
    )
    realised = demo.next_obs[:, list(PRESS_FEATURES)]
    assert np.median(np.abs(target - realised)) <= 0.25


def test_teachings_are_seeded_by_the_passed_generator(teacher, demo) -> None:
    again = teacher.demonstrate(np.random.default_rng(0))
    other = teacher.demonstrate(np.random.default_rng(1))
    assert again is not None and other is not None
    np.testing.assert_array_equal(again.obs, demo.obs)
    np.testing.assert_array_equal(again.hidden_actions, demo.hidden_actions)
    assert again.info == demo.info
    assert other.info["seed"] != demo.info["seed"]
    assert not np.array_equal(other.obs, demo.obs)
    assert teacher.records[-3] == teacher.records[-2] != teacher.records[-1]


def test_a_poor_or_shallow_stroke_is_judged_failed() -> None:
    env = HacksawEnv(HacksawConfig(n_frames=20))
    strict = KinestheticTeacher(env=env, person=PersonModel(min_good_frames=21, min_depth=0.0))
    assert strict.demonstrate(np.random.default_rng(0)) is None
    assert strict.records[-1].outcome == "poor" and not strict.records[-1].fell
    deep = KinestheticTeacher(env=env, person=PersonModel(min_good_frames=0, min_depth=0.1))
    assert deep.demonstrate(np.random.default_rng(0)) is None
    assert deep.records[-1].outcome == "shallow"
    slip = KinestheticTeacher(env=env, person=PersonModel(lapse_probability=1.0, min_depth=0.0))
    slip.demonstrate(np.random.default_rng(0))
    assert slip.records[-1].lapse
    assert strict.describe()["outcomes"] == {"stored": 0, "fell": 0, "shallow": 0, "poor": 1}


@pytest.mark.parametrize(
    ("change", "words"),
    [
        ({"intent": "sloppy"}, r"valid: \['expert', 'light'"),
        ({"transmission": 0.0}, "transmission must be a finite number > 0"),
        ({"reaction_delay": (0.3, 0.1)}, "0 <= low <= high"),
        ({"lapse_probability": 1.5}, r"lapse_probability must lie in \[0, 1\]"),
    ],
)
def test_bad_person_settings_name_the_valid_ones(change, words) -> None:
    with pytest.raises(TeachingError, match=words):
        PersonModel(**change)


# ------------------------------------------------------------------ with LATR
def test_latr_stores_no_failed_teaching_and_labels_with_its_estimator() -> None:
    torch.set_num_threads(1)
    config = HacksawConfig(n_frames=20)
    fails = KinestheticTeacher(config, PersonModel(min_good_frames=21, min_depth=0.0))
    model = LATRDQN(
        "MlpPolicy",
        gym.make(HACKSAW_ID, config=config),
        # k = 1, m = 2, ir = inf: requests at e = 4 and 6
        latr_config=LATRConfig(window=1, interval=2, improve_threshold=float("inf"), seed=0),
        teacher=fails,
        policy_kwargs=dict(net_arch=[16, 16]),
        learning_starts=20,
        batch_size=16,
        buffer_size=500,
        seed=0,
        verbose=0,
    )
    learn_episodes(model, 4)
    latr = model.latr
    assert latr.n_requests == 1 and latr.n_taught == 0 and len(latr.demo_buffer) == 0
    assert fails.records[-1].outcome == "poor" and latr.events[-1].outcome == "failed"
    good = KinestheticTeacher(config, PersonModel(min_good_frames=0, min_depth=0.0))
    model.teacher = good
    learn_episodes(model, 2)
    assert latr.n_requests == 2 and latr.n_taught == 1 and len(latr.demo_buffer) == 20
    assert latr.history[-1].n_demo == latr.config.schedule.n_demo_ini  # taught at e = 6
    # the learner's labels are its estimator's, never the teacher's hidden actions
    buf = latr.demo_buffer
    est = latr.estimator.estimate(buf.observations[:20], buf.next_observations[:20])
    np.testing.assert_array_equal(buf.actions[:20].ravel(), np.ravel(est.actions))
    labels, hidden = buf.actions[:20].ravel(), buf.hidden_actions[:20].ravel()
    assert not np.array_equal(labels, hidden)
    assert latr.history[-1].demo_accuracy == pytest.approx(np.mean(hidden == labels))
    assert good.env is not model.env  # the teaching ran in the teacher's own environment
