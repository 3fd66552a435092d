"""Demonstrations as Minari datasets: exact round trips, state-only data, the recorded teacher."""

import dataclasses
import json

import numpy as np
import pytest
from typer.testing import CliRunner

from latr.cli import app
from latr.core.teacher import TeachingError
from latr.envs.pendulum import SparseCartPoleEnv
from latr.teachers.minari_io import STATE_ONLY_KEY, load_minari, save_minari
from latr.teachers.recorded import (
    RecordedTeacher,
    default_pendulum_demos_path,
    load_demonstrations,
)

pytest.importorskip("minari", reason="the Minari extra is not installed")
FIELDS = ("obs", "next_obs", "rewards", "terminated", "truncated")


@pytest.fixture(scope="module")
def shipped():
    return load_demonstrations(default_pendulum_demos_path())


@pytest.fixture(scope="module")
def spaces():
    env = SparseCartPoleEnv()
    return env.observation_space, env.action_space


def _same(a, b):
    return all(np.array_equal(getattr(a, f), getattr(b, f)) for f in FIELDS)


def test_the_shipped_demonstrations_round_trip_exactly(tmp_path, shipped, spaces):
    path = save_minari(shipped, tmp_path / "pend", *spaces, "latr/pendulum-expert-v0")
    back = load_minari(path)
    assert len(back) == len(shipped) == 50
    assert all(_same(a, b) for a, b in zip(shipped, back, strict=True))
    pairs = zip(shipped, back, strict=True)
    assert all(np.array_equal(a.hidden_actions, b.hidden_actions) for a, b in pairs)
    meta = json.loads((path / "data" / "metadata.json").read_text())
    assert meta["dataset_id"] == "latr/pendulum-expert-v0" and meta[STATE_ONLY_KEY] is False
    # Minari itself reads it as a dataset of the same size
    import minari

    ds = minari.MinariDataset(path / "data")
    assert ds.total_episodes == 50 and ds.total_steps == sum(len(d) for d in shipped)


def test_state_only_demonstrations_are_marked_and_give_no_actions(tmp_path, shipped, spaces):
    person = [dataclasses.replace(d, hidden_actions=None, source="a person") for d in shipped[:3]]
    path = save_minari(person, tmp_path / "person", *spaces)
    meta = json.loads((path / "data" / "metadata.json").read_text())
    assert meta[STATE_ONLY_KEY] is True
    back = load_minari(path)
    assert [d.hidden_actions for d in back] == [None, None, None]
    assert all(_same(a, b) for a, b in zip(person, back, strict=True))


def test_the_recorded_teacher_replays_a_minari_dataset(tmp_path, shipped, spaces):
    path = save_minari(shipped[:5], tmp_path / "five", *spaces)
    teacher = RecordedTeacher(path, *spaces)
    assert len(teacher) == 5
    demo = teacher.demonstrate(np.random.default_rng(0))
    assert any(_same(demo, d) for d in shipped[:5])


def test_bad_datasets_and_mixes_are_refused(tmp_path, shipped, spaces):
    with pytest.raises(TeachingError, match="at least one"):
        save_minari([], tmp_path / "none", *spaces)
    mixed = [shipped[0], dataclasses.replace(shipped[1], hidden_actions=None)]
    with pytest.raises(TeachingError, match="two datasets"):
        save_minari(mixed, tmp_path / "mixed", *spaces)
    save_minari(shipped[:1], tmp_path / "one", *spaces)
    with pytest.raises(TeachingError, match="exists"):
        save_minari(shipped[:1], tmp_path / "one", *spaces)
    (tmp_path / "empty").mkdir()
    with pytest.raises(TeachingError, match="no Minari dataset"):
        load_minari(tmp_path / "empty")
    (tmp_path / "one" / "data" / "main_data.hdf5").write_bytes(b"not hdf5")
    with pytest.raises(TeachingError, match="not a readable Minari dataset"):
        load_minari(tmp_path / "one")


def test_cli_converts_the_shipped_record(tmp_path):
    out = tmp_path / "ds"
    res = CliRunner().invoke(app, ["demos", "to-minari", "--out", str(out)])
    assert res.exit_code == 0, res.output
    assert "50 episodes (with the teacher's actions)" in res.output
    again = CliRunner().invoke(app, ["demos", "to-minari", "--out", str(out)])
    assert again.exit_code == 2 and "exists" in again.output
    train = CliRunner().invoke(
        app,
        [
            "train",
            "--out",
            str(tmp_path / "r"),
            "--episodes",
            "5",
            "--k",
            "1",
            "--m",
            "2",
            "--ir",
            "inf",
            "--teacher",
            f"recorded:{out}",
        ],
    )
    assert train.exit_code == 0, train.output
