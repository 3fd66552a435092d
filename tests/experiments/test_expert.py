"""Tests of the pendulum expert, its training, recording, and the ``expert`` CLI."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import torch
from typer.testing import CliRunner

from latr.core.teacher import TeachingError
from latr.experiments.expert import (
    ExpertConfig,
    default_pendulum_expert_path,
    evaluate_success,
    load_pendulum_expert,
    make_pendulum_expert_teacher,
    record_demonstrations,
    train_pendulum_expert,
)
from latr.experiments.expert_cli import app
from latr.teachers.policy import PolicyTeacher
from latr.teachers.recorded import load_demonstrations

TINY = ExpertConfig(total_timesteps=600, learning_starts=100, eval_freq=300, n_eval_episodes=3)


def balance(obs: np.ndarray) -> int:
    return int(obs[2] + 0.5 * obs[3] + 0.05 * obs[0] + 0.1 * obs[1] > 0)


@pytest.fixture(scope="module")
def expert():  # type: ignore[no-untyped-def]
    return load_pendulum_expert()


def test_shipped_expert_succeeds(expert) -> None:  # type: ignore[no-untyped-def]
    assert default_pendulum_expert_path().is_file()
    net = expert.q_net.q_net  # the paper's Q-network: 150-150 tanh (IV-A-1)
    linear = [m.out_features for m in net if isinstance(m, torch.nn.Linear)]
    assert linear == [150, 150, 2]
    assert any(isinstance(m, torch.nn.Tanh) for m in net)
    assert evaluate_success(expert, 20, seed=0) >= 0.9


def test_evaluate_success_tells_good_from_bad() -> None:
    assert evaluate_success(balance, 5, seed=0) == 1.0
    assert evaluate_success(lambda obs: 0, 5, seed=0) == 0.0
    with pytest.raises(ValueError, match="n_episodes"):
        evaluate_success(balance, 0)


def test_expert_teacher_hides_its_actions(expert) -> None:  # type: ignore[no-untyped-def]
    teacher = make_pendulum_expert_teacher(expert)
    demo = teacher.demonstrate(np.random.default_rng(1))
    assert demo is not None and demo.episode_return == 1.0
    assert demo.hidden_actions is not None
    np.testing.assert_array_equal(
        demo.hidden_actions, expert.predict(demo.obs, deterministic=True)[0]
    )


def test_training_is_seeded_and_atomic(tmp_path: Path) -> None:
    a, sa = train_pendulum_expert(tmp_path / "a.zip", seed=3, config=TINY)
    b, _ = train_pendulum_expert(tmp_path / "b.zip", seed=3, config=TINY)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.zip", "b.zip"]
    for (ka, va), (kb, vb) in zip(
        a.policy.state_dict().items(), b.policy.state_dict().items(), strict=True
    ):
        assert ka == kb
        torch.testing.assert_close(va, vb, rtol=0, atol=0)
    # checkpoints every eval_freq steps, then the final weights (SB3 rolls out in train_freq chunks)
    steps = [step for step, _ in sa["history"]]
    assert steps[:2] == [300, 600] and steps[-1] == a.num_timesteps >= TINY.total_timesteps
    assert sa["best_success"] == max(rate for _, rate in sa["history"])
    loaded = load_pendulum_expert(tmp_path / "a.zip")
    obs = np.random.default_rng(0).normal(size=(8, 4)).astype(np.float32)
    np.testing.assert_array_equal(
        loaded.predict(obs, deterministic=True)[0], a.predict(obs, deterministic=True)[0]
    )


def test_load_expert_errors(tmp_path: Path) -> None:
    with pytest.raises(TeachingError, match="no expert model"):
        load_pendulum_expert(tmp_path / "absent.zip")
    (tmp_path / "junk.zip").write_bytes(b"junk")
    with pytest.raises(TeachingError, match="not a Stable-Baselines3 DQN save"):
        load_pendulum_expert(tmp_path / "junk.zip")


def test_record_demonstrations(tmp_path: Path) -> None:
    teacher = PolicyTeacher(balance, "latr/SparseCartPole-v0")
    demos = record_demonstrations(teacher, 3, tmp_path / "d.npz", np.random.default_rng(0))
    loaded = load_demonstrations(tmp_path / "d.npz")
    assert len(loaded) == len(demos) == 3
    assert [d.info["seed"] for d in loaded] == [d.info["seed"] for d in demos]
    np.testing.assert_array_equal(loaded[2].hidden_actions, demos[2].hidden_actions)


def test_record_gives_up_without_writing(tmp_path: Path) -> None:
    teacher = PolicyTeacher(lambda obs: 0, "latr/SparseCartPole-v0")  # always fails
    with pytest.raises(TeachingError, match="0 of 2 teachings succeeded"):
        record_demonstrations(teacher, 2, tmp_path / "d.npz", np.random.default_rng(0))
    assert list(tmp_path.iterdir()) == []


def test_cli_train_and_record(tmp_path: Path) -> None:
    runner = CliRunner()
    model = tmp_path / "m.zip"
    result = runner.invoke(
        app, ["train", "--out", str(model), "--timesteps", "300", "--eval-episodes", "2"]
    )
    assert result.exit_code == 0, result.output
    assert "success rate" in result.output and model.is_file()
    out = tmp_path / "d.npz"
    shipped = str(default_pendulum_expert_path())
    result = runner.invoke(
        app, ["record", "--model", shipped, "--episodes", "2", "--out", str(out), "--seed", "1"]
    )
    assert result.exit_code == 0, result.output
    assert "2 episodes" in result.output
    assert len(load_demonstrations(out)) == 2
    result = runner.invoke(app, ["record", "--model", str(tmp_path / "no.zip"), "--out", str(out)])
    assert result.exit_code != 0


def test_cli_default_matches_config() -> None:
    from latr.experiments.expert_cli import DEFAULT_TIMESTEPS

    assert DEFAULT_TIMESTEPS == ExpertConfig().total_timesteps
