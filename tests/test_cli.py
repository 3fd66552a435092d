import numpy as np
import pytest
from typer.testing import CliRunner

from latr.cli import app

runner = CliRunner()


def _ok(args):
    res = runner.invoke(app, args)
    assert res.exit_code == 0, res.output
    return res.output


def _err(args):
    res = runner.invoke(app, args)
    assert res.exit_code == 2, res.output
    return res.output


def test_train_plot_and_agent(tmp_path):
    out = tmp_path / "run"
    text = _ok(
        ["train", "--out", str(out), "--episodes", "6", "--ir", "inf", "--k", "1", "--m", "2"]
    )
    assert "6 episodes" in text and "requests 2" in text
    for name in ("episodes.csv", "summary.json", "agent/latr.json", "agent/demo_buffer.npz"):
        assert (out / name).exists()
    assert list((out / "tb").rglob("events.out.tfevents*"))
    assert "wrote" in _ok(["plot", str(out)])
    assert (out / "run.png").stat().st_size > 10_000


def test_train_plain(tmp_path):
    text = _ok(["train", "--out", str(tmp_path / "p"), "--episodes", "3", "--ir", "none"])
    assert "requests 0" in text


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--env", "Nope-v9"], "unknown environment id 'Nope-v9'; this project's: latr/"),
        (["--ir", "-1"], "--ir must be >= 0"),
        (["--ir", "abc"], "--ir must be a number"),
        (["--k", "0"], "window k must be an integer >= 1"),
        (["--m", "0"], "interval m must be an integer >= 1"),
        (["--algo", "ppo"], "valid: ddpg, dqn, qrdqn, sac, td3"),
        (["--teacher", "magic"], "valid: expert | recorded:PATH"),
        (["--rule", "ratio"], "valid rules: paper, sign_aware"),
    ],
)
def test_train_bad_input(tmp_path, args, message):
    out = tmp_path / "bad"
    text = _err(["train", "--out", str(out), "--episodes", "2", *args])
    assert message in " ".join(text.split())
    assert not (out / "summary.json").exists()


def test_corrupt_demonstration_file(tmp_path):
    bad = tmp_path / "demos.npz"
    bad.write_bytes(b"\x00garbage")
    text = _err(["train", "--out", str(tmp_path / "r"), "--teacher", f"recorded:{bad}"])
    assert str(bad) in " ".join(text.split())
    np.savez(tmp_path / "wrong.npz", obs=np.zeros((3, 4)))
    _err(["train", "--out", str(tmp_path / "r"), "--teacher", f"recorded:{tmp_path / 'wrong.npz'}"])


def test_teacher_space_mismatch(tmp_path):
    text = _err(["train", "--out", str(tmp_path / "r"), "--env", "MountainCar-v0"])
    assert "expert teaches latr/SparseCartPole-v0 only" in text


def test_bench_prints_ratios():
    text = _ok(["bench", "--frames", "30", "--warmup", "300"])
    assert "SB3 DQN" in text and "LATR N_demo=20" in text and "x DQN" in text


def test_reproduce_quick_cli(tmp_path):
    out = tmp_path / "sweep"
    text = _ok(
        ["reproduce", "pendulum", "--quick", "--seeds", "1", "--episodes", "8", "--out", str(out)]
    )
    assert "latr_ir10.0" in text and (out / "fig3.png").is_file()
    assert "wrote" in _ok(["plot", str(out)])


def test_evaluate_saved_agent(tmp_path):
    out = tmp_path / "run"
    _ok(["train", "--out", str(out), "--episodes", "3", "--ir", "none"])
    text = _ok(["evaluate", str(out), "--episodes", "2", "--epsilon", "0", "--epsilon", "1"])
    assert "success_eps0=" in text and "success_eps1=0.0" in text  # all-random play never stands
    assert (out / "evaluation.md").is_file()
    assert "no saved agent" in " ".join(_err(["evaluate", str(tmp_path)]).split())


def test_reproduce_overrides_reach_the_settings(tmp_path):
    import json

    out = tmp_path / "sweep"
    args = ["reproduce", "pendulum", "--quick", "--seeds", "1", "--episodes", "6", "--out"]
    _ok([*args, str(out), "--ir", "2", "--no-dqn", "--gamma", "0.9"])
    settings = json.loads((out / "settings.json").read_text())
    assert settings["irs"] == [2.0] and settings["include_dqn"] is False
    assert settings["dqn"]["gamma"] == 0.9 and settings["dqn"]["target_update_interval"] == 100
    assert sorted(p.name for p in (out / "runs").iterdir()) == ["latr_ir2.0"]
    bad_gamma = " ".join(_err([*args, str(tmp_path / "b"), "--gamma", "1.5"]).split())
    assert "gamma must lie in (0, 1]" in bad_gamma
    bad_ir = " ".join(_err([*args, str(tmp_path / "c"), "--ir", "-1"]).split())
    assert "ir must be a number >= 0" in bad_ir
    assert not (tmp_path / "b").exists() and not (tmp_path / "c").exists()


def test_reproduce_trigger_cli(tmp_path):
    out = tmp_path / "trig"
    text = _ok(["reproduce", "trigger", "--out", str(out), "--sequences", "3", "--episodes", "40"])
    assert "## rule = paper" in text and (out / "trigger.png").is_file()
    err = _err(["reproduce", "trigger", "--out", str(out), "--sweep", str(out)])
    assert "not a sweep" in " ".join(err.split())
