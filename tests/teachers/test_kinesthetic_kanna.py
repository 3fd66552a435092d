"""The simulated person who teaches the kanna by pushing on the forearms."""

from __future__ import annotations

import numpy as np
import pytest

from latr.core.teacher import TeachingError
from latr.envs.tools.kanna import KannaConfig
from latr.teachers.kinesthetic_kanna import KANNA_OUTCOMES, KannaPerson, KannaTeacher


@pytest.fixture(scope="module")
def teacher() -> KannaTeacher:
    return KannaTeacher(KannaConfig())


def test_a_stored_teaching_holds_states_and_hidden_actions_only(teacher: KannaTeacher) -> None:
    demo = teacher.demonstrate(np.random.default_rng(2))  # seed 2: a stored teaching
    record = teacher.records[-1]
    assert record.outcome == "stored" and record.failures == ()
    assert demo is not None
    assert demo.obs.shape == (60, 20) and demo.next_obs.shape == (60, 20)
    np.testing.assert_array_equal(demo.obs[1:], demo.next_obs[:-1])
    assert demo.rewards[-1] == 1.0 and demo.terminated[-1] and not demo.truncated.any()
    assert demo.hidden_actions is not None and demo.hidden_actions.shape == (60,)
    assert ((0 <= demo.hidden_actions) & (demo.hidden_actions < 25)).all()
    # the person pressed the head (left) hard and held the tail (right) back
    assert record.push[1] > 50.0 and record.push[0] < 0.0
    assert record.press[1] > 15.0 > 8.0 > record.press[0]
    assert demo.info["press_left"] == record.press[1]


def test_a_failed_teaching_is_rejected_and_not_stored() -> None:
    light = KannaPerson(intent_right=(4.0, 4.0), intent_left=(4.0, 4.0), lapse_probability=0.0)
    teacher = KannaTeacher(KannaConfig(), light)
    assert teacher.demonstrate(np.random.default_rng(0)) is None  # F_def's press skips
    record = teacher.records[-1]
    assert record.outcome == "failed" and "skip" in record.failures
    assert teacher.describe()["outcomes"] == {"stored": 0, "fell": 0, "failed": 1}


def test_a_teaching_is_reproducible_from_the_generator(teacher: KannaTeacher) -> None:
    a = teacher.demonstrate(np.random.default_rng(5))
    b = teacher.demonstrate(np.random.default_rng(5))
    assert teacher.records[-1] == teacher.records[-2]
    if a is not None and b is not None:
        np.testing.assert_array_equal(a.obs, b.obs)
    else:
        assert a is None and b is None


def test_describe_counts_the_outcomes(teacher: KannaTeacher) -> None:
    d = teacher.describe()
    assert set(d["outcomes"]) == set(KANNA_OUTCOMES)
    assert sum(d["outcomes"].values()) == d["teachings"] == len(teacher.records)
    assert d["person"]["intent_left"] == (17.0, 21.0)


@pytest.mark.parametrize(
    ("field", "value", "match"),
    [
        ("intent_left", (21.0, 17.0), "low <= high"),
        ("transmission", (0.0, 0.15), "> 0"),
        ("rest_press", (8.6,), "two finite numbers"),
        ("max_force", -1.0, "> 0"),
        ("max_lift", float("nan"), ">= 0"),
        ("transmission_error", 1.0, r"\[0, 1\)"),
        ("lapse_probability", 1.5, r"\[0, 1\]"),
    ],
)
def test_a_bad_person_is_refused(field: str, value: object, match: str) -> None:
    with pytest.raises(TeachingError, match=match):
        KannaPerson(**{field: value})  # type: ignore[arg-type]


def test_an_env_of_another_config_is_refused(teacher: KannaTeacher) -> None:
    with pytest.raises(TeachingError, match="either config or an env"):
        KannaTeacher(KannaConfig(keep_board=True), env=teacher.env)
