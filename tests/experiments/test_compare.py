import json

import pytest

from latr.experiments.compare import compare, load_runs
from latr.experiments.pendulum_results import PendulumSettings
from latr.experiments.runner import EPISODE_COLUMNS, episodes_csv


def _sweep(root, successes_by_run):
    """A sweep directory holding runs with the given per-episode successes."""
    root.mkdir(parents=True)
    (root / "settings.json").write_text(json.dumps(PendulumSettings().to_dict()))
    for (algo, seed), successes in successes_by_run.items():
        run = root / "runs" / algo / f"seed{seed}"
        run.mkdir(parents=True)
        rows = []
        for i, s in enumerate(successes):
            row = dict.fromkeys(EPISODE_COLUMNS, "")
            row.update(episode=i + 1, reward=1.0 if s else -1.0, success=s, requested=int(i == 2))
            rows.append(row)
        (run / "episodes.csv").write_text(episodes_csv(rows))
        (run / "summary.json").write_text("{}")
    return root


def test_windows_seeds_and_truncation_by_hand(tmp_path):
    a = _sweep(
        tmp_path / "a",
        {("dqn", 0): [0, 0, 1, 1, 1, 0], ("dqn", 1): [1, 1, 1, 1, 0, 0], ("dqn", 2): [1] * 6},
    )
    b = _sweep(tmp_path / "b", {("latr_ir10.0", 0): [0, 1, 0, 1]})
    rows = compare([a, b], tmp_path / "out", seeds=[0, 1], episodes=4, window=2)
    ra, rb = rows
    assert ra["runs"] == 2
    assert ra["success_1-2"] == "0.500 +- 0.500"  # seed0: 0, seed1: 1
    assert ra["success_3-4"] == "1.000 +- 0.000"
    assert ra["success_all"] == 0.75 and ra["requests"] == 1.0
    assert rb["success_1-2"] == "0.500 +- 0.000" and rb["sweep"] == "b"
    text = (tmp_path / "out" / "compare.md").read_text()
    assert "| a | dqn | 2 | 0.500 +- 0.500 | 1.000 +- 0.000 |" in text
    assert (tmp_path / "out" / "compare.png").is_file()


def test_bad_input(tmp_path):
    a = _sweep(tmp_path / "a", {("dqn", 0): [0, 1]})
    with pytest.raises(FileNotFoundError, match="not a sweep"):
        load_runs(tmp_path)
    with pytest.raises(ValueError, match="fewer than 5"):
        load_runs(a, episodes=5)
    with pytest.raises(ValueError, match="labels must differ"):
        compare([a, a], tmp_path / "o")
    with pytest.raises(ValueError, match="no finished runs"):
        compare([a], tmp_path / "o", seeds=[7])
    with pytest.raises(ValueError, match="no finished runs"):
        compare([a], tmp_path / "o", algorithms=["latr_ir1.0"])
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize(
    ("corrupt", "message"),
    [
        ({"settings.json": "{not json"}, "settings.json is not valid JSON"),
        ({"settings.json": '{"episodes": 3}'}, "missing key(s) seeds, irs"),
        ({"settings.json": "[1, 2]"}, "settings.json must hold a JSON object, not a list"),
        ({"runs/dqn/seed0/episodes.csv": "episode,reward\n1,1\n"}, "lacks the column(s) length"),
        ({"runs/dqn/seed0/episodes.csv": None}, "no episodes.csv at"),
    ],
)
def test_corrupt_sweep_files_are_named(tmp_path, corrupt, message):
    a = _sweep(tmp_path / "a", {("dqn", 0): [0, 1]})
    ((name, text),) = corrupt.items()
    if text is None:
        (a / name).unlink()
    else:
        (a / name).write_text(text)
    with pytest.raises((ValueError, FileNotFoundError)) as err:
        compare([a], tmp_path / "o")
    assert message in str(err.value) and str(a / name) in str(err.value)
    assert not (tmp_path / "o").exists()


def test_evaluation_markdown_means_per_algorithm():
    from latr.experiments.evaluate import evaluation_markdown

    rows = [
        {"run": "runs/dqn/seed0", "success_eps0": 1.0, "success_eps0.2": 0.5},
        {"run": "runs/dqn/seed1", "success_eps0": 0.5, "success_eps0.2": 0.0},
        {"run": "runs/latr_ir1.0/seed0", "success_eps0": 0.9, "success_eps0.2": 0.95},
    ]
    text = evaluation_markdown(rows, 50)
    assert "| dqn | 2 | 0.750 (1) | 0.250 (0) |" in text
    assert "| latr_ir1.0 | 1 | 0.900 (1) | 0.950 (1) |" in text
    single = evaluation_markdown([{"run": "agent", "success_eps0": 1.0}], 5)
    assert "Mean per algorithm" not in single
