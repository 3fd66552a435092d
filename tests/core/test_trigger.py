import math

import numpy as np
import pytest

from latr.core.trigger import TeachingTrigger, TriggerConfigError, improvement_ratio, window_means


def test_window_means_worked_by_hand():
    # k = 2: 2k + 1 = 5 rewards; past = mean(r_{t-4}..r_{t-2}), recent = mean(r_{t-1}, r_t)
    rewards = [100.0, 1.0, 2.0, 3.0, 4.0, 6.0]
    recent, past = window_means(rewards, 2)
    assert recent == pytest.approx(5.0)
    assert past == pytest.approx(2.0)


def test_no_request_before_2k_plus_1_rewards():
    trig = TeachingTrigger(window=2, improve_threshold=math.inf, interval=1)
    assert window_means([1.0] * 4, 2) is None
    assert not trig.needs_teaching([1.0] * 4)
    assert trig.needs_teaching([1.0] * 5)


def test_paper_rule_threshold():
    rewards = [1.0, 1.0, 1.0, 2.0, 2.0]  # k = 2: past = 1, recent = 2: ratio 2
    assert TeachingTrigger(window=2, improve_threshold=2.0).needs_teaching(rewards)
    assert not TeachingTrigger(window=2, improve_threshold=1.9).needs_teaching(rewards)


def test_paper_rule_negative_rewards_reads_improvement_as_worse():
    # from -1 to -0.5 is an improvement, but the paper's ratio is 0.5
    rewards = [-1.0, -1.0, -1.0, -0.5, -0.5]
    assert improvement_ratio(-0.5, -1.0, "paper") == pytest.approx(0.5)
    assert improvement_ratio(-0.5, -1.0, "sign_aware") == pytest.approx(1.5)
    assert TeachingTrigger(window=2, improve_threshold=1.0).needs_teaching(rewards)
    assert not TeachingTrigger(window=2, improve_threshold=1.0, rule="sign_aware").needs_teaching(
        rewards
    )


def test_sign_aware_equals_paper_for_positive_past():
    for recent in (-3.0, 0.0, 0.5, 2.0):
        assert improvement_ratio(recent, 2.0, "sign_aware") == pytest.approx(
            improvement_ratio(recent, 2.0, "paper")
        )


def test_zero_past_case():
    for rule in ("paper", "sign_aware"):
        assert improvement_ratio(1.0, 0.0, rule) == math.inf
        assert improvement_ratio(-1.0, 0.0, rule) == -math.inf
        assert improvement_ratio(0.0, 0.0, rule) == 1.0
    # all -1 then rises to mean 0 over the past window
    assert TeachingTrigger(window=1, improve_threshold=10.0).needs_teaching([1.0, -1.0, -1.0])
    assert not TeachingTrigger(window=1, improve_threshold=10.0).needs_teaching([1.0, -1.0, 1.0])


@pytest.mark.parametrize("rule", ["paper", "sign_aware"])
def test_infinite_threshold_always_zero_never(rule):
    cases = [[1.0] * 11, [-1.0] * 11, [0.0] * 11, [-1.0] * 6 + [1.0] * 5, [1.0] * 6 + [-1.0] * 5]
    for rewards in cases:
        assert TeachingTrigger(improve_threshold=math.inf, rule=rule).needs_teaching(rewards)
        assert not TeachingTrigger(improve_threshold=0.0, rule=rule).needs_teaching(rewards)


def test_interval():
    trig = TeachingTrigger(window=1, improve_threshold=math.inf, interval=5)
    rewards = [0.0] * 20
    asked = [e for e in range(1, 21) if trig.should_request(rewards, e)]
    assert asked == [5, 10, 15, 20]


def test_table1_regime_all_failures():
    # early pendulum training: every episode -1 -> ratio 1: ir = 1 and 10 request, 0.5 does not
    rewards = [-1.0] * 11
    assert TeachingTrigger(improve_threshold=10.0).needs_teaching(rewards)
    assert TeachingTrigger(improve_threshold=1.0).needs_teaching(rewards)
    assert not TeachingTrigger(improve_threshold=0.5).needs_teaching(rewards)


@pytest.mark.parametrize(
    "kwargs",
    [
        {"window": 0},
        {"interval": 0},
        {"improve_threshold": -0.1},
        {"improve_threshold": math.nan},
        {"rule": "ratio"},
        {"strict": "yes"},
    ],
)
def test_bad_parameters(kwargs):
    with pytest.raises(TriggerConfigError):
        TeachingTrigger(**kwargs)


def test_strict_comparison_turns_ties_into_no_request():
    # all successes (or all failures): both means equal, ratio exactly 1
    for rewards in ([1.0] * 11, [-1.0] * 11):
        assert TeachingTrigger(improve_threshold=1.0).needs_teaching(rewards)
        assert not TeachingTrigger(improve_threshold=1.0, strict=True).needs_teaching(rewards)
    # below the threshold both comparisons request; ir = inf / 0 keep their meaning
    rising = [1.0] * 6 + [0.5] * 5  # ratio 0.5
    assert TeachingTrigger(improve_threshold=1.0, strict=True).needs_teaching(rising)
    assert TeachingTrigger(improve_threshold=math.inf, strict=True).needs_teaching([1.0] * 11)
    assert not TeachingTrigger(improve_threshold=0.0, strict=True).needs_teaching([-1.0] * 11)


@pytest.mark.parametrize("rule", ["paper", "sign_aware"])
@pytest.mark.parametrize("strict", [False, True])
@pytest.mark.parametrize("ir", [0.0, 0.5, 1.0, 10.0, math.inf])
def test_replay_equals_should_request(rule, strict, ir):
    rng = np.random.default_rng(3)
    pm1 = np.where(rng.random((4, 60)) < 0.6, 1.0, -1.0)  # many ties and zero means
    cont = rng.normal(0.2, 1.0, (3, 60))
    for window, interval in ((5, 5), (2, 3), (1, 1)):
        trig = TeachingTrigger(window, ir, interval, rule, strict)
        for rewards in (pm1, cont):
            got = trig.replay(rewards)
            want = [
                [trig.should_request(list(r[: e - 1]), e) for e in range(1, r.size + 1)]
                for r in rewards
            ]
            assert got.tolist() == want
            assert trig.replay(rewards[0]).tolist() == want[0]


def test_replay_counts_all_checks_of_a_750_episode_run():
    # e = 15, 20, ..., 750: 148 checks, the paper's Table I count at ir = 10
    assert TeachingTrigger(improve_threshold=math.inf).replay(np.ones(750)).sum() == 148
