import json
import math
from dataclasses import replace

import numpy as np
import pytest

from latr.experiments.pendulum import (
    PendulumSettings,
    moving_average,
    reproduce,
    requests_summary,
    settings_from_dict,
    table1_markdown,
    table1_rows,
)
from latr.experiments.runner import DQNSettings, read_episodes


@pytest.fixture(scope="module")
def tiny():
    return replace(
        PendulumSettings(),
        episodes=12,
        seeds=1,
        irs=(math.inf,),
        window=1,
        interval=2,
        dqn=replace(DQNSettings(), net_arch=(16, 16), learning_starts=50),
    )


def test_moving_average_by_hand():
    np.testing.assert_allclose(moving_average(np.array([1, 3, 5, 7.0]), 2), [1, 2, 4, 6])


def test_reproduce_writes_and_resumes(tmp_path, tiny):
    out = reproduce(tmp_path / "sweep", tiny, workers=2, show_progress=False)
    for name in ("fig3.png", "table1.csv", "table1.md", "settings.json"):
        assert (out / name).is_file()
    assert settings_from_dict(json.loads((out / "settings.json").read_text())) == tiny
    latr = read_episodes(out / "runs" / "latr_irinf" / "seed0")
    assert len(latr["episode"]) == 12
    # k = 1, m = 2, ir = inf: requests at e = 4, 6, 8, 10, 12
    assert np.nansum(latr["requested"]) == 5
    dqn = read_episodes(out / "runs" / "dqn" / "seed0")
    assert np.all(np.isnan(dqn["requested"]))
    rows = {r["algorithm"]: r for r in table1_rows({"dqn": [dqn], "latr_irinf": [latr]}, tiny)}
    assert rows["latr_irinf"]["requests_mean"] == 5.0 and rows["dqn"]["requests_mean"] == 0.0
    assert rows["dqn"]["paper_requests"] == ""  # the paper's counts are over 750 episodes
    assert "are not shown" in (out / "table1.md").read_text()
    full = table1_rows({"dqn": [dqn]}, replace(tiny, episodes=750))
    assert full[0]["paper_requests"] == 0.0
    assert "dqn: runs  1, requests 0.0 (paper n/a)" in requests_summary(out, tiny)
    assert "(paper 0.0)" in requests_summary(out, replace(tiny, episodes=750))
    assert "| latr_irinf | 1 | 5.0 +- 0.0 |" in (out / "table1.md").read_text()
    # resuming skips finished runs
    stamp = (out / "runs" / "dqn" / "seed0" / "summary.json").stat().st_mtime_ns
    reproduce(out, tiny, workers=1, show_progress=False)
    assert (out / "runs" / "dqn" / "seed0" / "summary.json").stat().st_mtime_ns == stamp
    # another sweep's settings in the same directory is refused
    with pytest.raises(ValueError, match="other settings or another teacher"):
        reproduce(out, replace(tiny, episodes=13), workers=1, show_progress=False)


def test_table1_markdown_shows_paper_values(tiny):
    rows = [
        {
            "algorithm": "latr_ir1.0",
            "runs": 2,
            "requests_mean": 50.0,
            "requests_std": 3.0,
            "paper_requests": 59.3,
            "success_rate": 0.5,
            "success_last100": 0.9,
        }
    ]
    assert "| latr_ir1.0 | 2 | 50.0 +- 3.0 | 59.3 | 0.5 | 0.9 |" in table1_markdown(rows, tiny)


def test_sensitivity_table(tmp_path):
    from latr.experiments.pendulum import sensitivity

    out = sensitivity(
        tmp_path, grid=((2.0, 1.0), (1.0, 0.0)), seeds=1, episodes=6, workers=2, show_progress=False
    )
    text = (out / "sensitivity.md").read_text()
    assert "| 2 | 1 |" in text and "| 1 | 0 |" in text
    assert (out / "sensitivity.png").is_file()
    assert (out / "ndemo2_rd1" / "runs" / "latr_ir1.0" / "seed0" / "episodes.csv").is_file()
