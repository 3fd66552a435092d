import pytest

from latr.core.schedule import DemoSchedule, ScheduleConfigError


def test_worked_values():
    s = DemoSchedule(n_demo_ini=10, decay_ratio=2)
    assert [s.n_demo(e, 20) for e in range(20, 27)] == [10, 8, 6, 4, 2, 0, 0]
    s = DemoSchedule(n_demo_ini=5.5, decay_ratio=0.5)
    # floor(5.5 - 0.5 d): d=0 -> 5, d=1 -> 5, d=2 -> 4, d=9 -> 1, d=10 -> 0 (0.5 < 1)
    assert [s.n_demo(d, 0) for d in (0, 1, 2, 9, 10)] == [5, 5, 4, 1, 0]


def test_no_teaching_yet_and_below_one():
    s = DemoSchedule(n_demo_ini=0.9, decay_ratio=0.0)
    assert s.n_demo(3, 3) == 0
    assert DemoSchedule().n_demo(7, None) == 0


@pytest.mark.parametrize("kwargs", [{"n_demo_ini": -1}, {"decay_ratio": float("inf")}])
def test_bad(kwargs):
    with pytest.raises(ScheduleConfigError):
        DemoSchedule(**kwargs)
