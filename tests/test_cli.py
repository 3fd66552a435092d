import json
import os
import shutil
import tempfile

import numpy as np
import pytest
from typer.testing import CliRunner

from latr.cli import app
from latr.experiments.pendulum_results import PendulumSettings

runner = CliRunner()


def _ok(args):
    res = runner.invoke(app, args)
    assert res.exit_code == 0, res.output
    return res.output


def _err(args):
    res = runner.invoke(app, args)
    assert res.exit_code == 2, res.output
    return res.output


def _listing(root):
    return sorted(str(p.relative_to(root)) for p in root.rglob("*"))


def _refused(args, root, *expected):
    """Run a bad command: exit 2, one ``error:`` line holding ``expected``, nothing created."""
    before = _listing(root)
    res = runner.invoke(app, [str(a) for a in args])
    assert res.exit_code == 2, res.output
    assert res.exception is None or isinstance(res.exception, SystemExit), res.exception
    lines = res.output.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), res.output
    for text in expected:
        assert str(text) in lines[0], (text, lines[0])
    assert _listing(root) == before
    return lines[0]


def _sys_is_read_only():
    if not os.path.isdir("/sys"):
        return False
    try:
        os.rmdir(tempfile.mkdtemp(dir="/sys"))
    except OSError:
        return True
    return False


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
        (["--algo", "ppo"], "valid: ddpg, double_dqn, dqn, qrdqn, sac, td3"),
        (["--teacher", "magic"], "valid: expert | recorded:PATH"),
        (["--rule", "ratio"], "valid rules: paper, sign_aware"),
    ],
)
def test_train_bad_input(tmp_path, args, message):
    out = tmp_path / "bad"
    _refused(["train", "--out", out, "--episodes", "2", *args], tmp_path, message)
    assert not out.exists()


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (
            ["--algo", "td3"],
            "algorithm 'td3' needs a Box action space, latr/SparseCartPole-v0 has Discrete(2); "
            "valid for it: double_dqn, dqn, qrdqn",
        ),
        (["--algo", "sac", "--ir", "none"], "valid for it: double_dqn, dqn, qrdqn"),
        (
            ["--algo", "qrdqn", "--env", "Pendulum-v1", "--ir", "none"],
            "needs a Discrete action space, Pendulum-v1 has Box(-2.0, 2.0, (1,), float32); "
            "valid for it: ddpg, sac, td3",
        ),
        (["--n-demo-ini", "-1"], "n_demo_ini must be a finite number >= 0"),
        (["--decay-ratio", "nan"], "decay_ratio"),
        (["--teacher", "recorded:"], "unknown teacher 'recorded:'"),
    ],
)
def test_train_bad_algorithm_and_schedule(tmp_path, args, message):
    _refused(["train", "--out", tmp_path / "r", "--episodes", "2", *args], tmp_path, message)


def test_train_out_that_cannot_be_written(tmp_path):
    (tmp_path / "file").write_text("x")
    base = ["train", "--episodes", "2", "--ir", "none", "--out"]
    _refused([*base, tmp_path / "file"], tmp_path, "--out", "is an existing file, not a dir")
    _refused([*base, tmp_path / "file" / "run"], tmp_path, "lies below the file")
    if _sys_is_read_only():
        _refused([*base, "/sys/latr-run"], tmp_path, "cannot be created: /sys is not writable")


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes into read-only directories")
def test_train_into_a_read_only_dir(tmp_path):
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o500)
    try:
        _refused(["train", "--ir", "none", "--out", ro], tmp_path, "is not writable")
        _refused(["train", "--ir", "none", "--out", ro / "run"], tmp_path, "cannot be created")
    finally:
        ro.chmod(0o700)


def test_typer_checks_name_the_option(tmp_path):
    for args, option in [
        (["train", "--out", tmp_path / "r", "--seed", "-1"], "--seed"),
        (["train", "--out", tmp_path / "r", "--episodes", "0"], "--episodes"),
        (["reproduce", "pendulum", "--out", tmp_path / "s", "--workers", "0"], "--workers"),
        (["reproduce", "sensitivity", "--out", tmp_path / "s", "--workers", "-2"], "--workers"),
    ]:
        res = runner.invoke(app, [str(a) for a in args])
        assert res.exit_code == 2 and f"Invalid value for '{option}'" in res.output, res.output
    assert _listing(tmp_path) == []


def test_corrupt_demonstration_file(tmp_path):
    bad = tmp_path / "demos.npz"
    bad.write_bytes(b"\x00garbage")
    _refused(["train", "--out", tmp_path / "r", "--teacher", f"recorded:{bad}"], tmp_path, bad)
    np.savez(tmp_path / "wrong.npz", obs=np.zeros((3, 4)))
    wrong = tmp_path / "wrong.npz"
    _refused(["train", "--out", tmp_path / "r", "--teacher", f"recorded:{wrong}"], tmp_path, wrong)


def test_teacher_space_mismatch(tmp_path):
    text = _refused(["train", "--out", tmp_path / "r", "--env", "MountainCar-v0"], tmp_path)
    assert "expert teaches latr/SparseCartPole-v0 only" in text


def test_train_refuses_a_dir_holding_a_run_unless_overwrite(tmp_path):
    out = tmp_path / "run"
    args = ["train", "--out", str(out), "--episodes", "3", "--ir", "none"]
    _ok(args)
    _ok(["plot", str(out)])
    (out / "notes.txt").write_text("mine")
    stamp = (out / "summary.json").stat().st_mtime_ns
    _refused(args, tmp_path, "already holds a run (episodes.csv, summary.json, agent, tb, run.png)")
    _refused([*args, "--overwrite", "--ir", "-1"], tmp_path, "--ir must be >= 0")  # kept
    assert (out / "summary.json").stat().st_mtime_ns == stamp
    old_events = list((out / "tb").rglob("events.out.tfevents*"))
    _ok([*args, "--overwrite", "--seed", "1"])
    assert json.loads((out / "summary.json").read_text())["seed"] == 1
    (events,) = (out / "tb").rglob("events.out.tfevents*")  # the old run's logs are gone
    assert events not in old_events
    assert not (out / "run.png").exists() and (out / "notes.txt").read_text() == "mine"


def test_bench_prints_ratios():
    text = _ok(["bench", "--frames", "30", "--warmup", "300"])
    assert "SB3 DQN" in text and "LATR N_demo=20" in text and "x DQN" in text
    assert "fast N_demo=20" in text  # both backends


def test_bench_sweep_ends_with_the_fast_backends_ratio():
    lines = _ok(["bench", "--sweep", "--updates", "10"]).strip().splitlines()
    assert any(line.startswith("fast backend, R = 20") for line in lines)
    assert lines[-1].startswith("fast backend: ") and "x SB3 (R = " in lines[-1]


def test_evaluate_saved_agent(tmp_path):
    out = tmp_path / "run"
    _ok(["train", "--out", str(out), "--episodes", "3", "--ir", "none"])
    text = _ok(["evaluate", str(out), "--episodes", "2", "--epsilon", "0", "--epsilon", "1"])
    assert "success_eps0=" in text and "success_eps1=0.0" in text  # all-random play never stands
    assert (out / "evaluation.md").is_file()
    assert "no saved agent" in _refused(["evaluate", tmp_path], tmp_path)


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
    (out / "fig3.png").unlink()
    assert "wrote" in _ok(["plot", str(out)]) and (out / "fig3.png").is_file()


def test_reproduce_trigger_cli(tmp_path):
    out = tmp_path / "trig"
    text = _ok(["reproduce", "trigger", "--out", str(out), "--sequences", "3", "--episodes", "40"])
    assert "## rule = paper" in text and (out / "trigger.png").is_file()
    err = _err(["reproduce", "trigger", "--out", str(out), "--sweep", str(out)])
    assert "not a sweep" in " ".join(err.split())


# ---- bad inputs of plot, compare, evaluate and the reproductions -------------------------
@pytest.fixture(scope="module")
def plain_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("plain") / "run"
    _ok(["train", "--out", str(out), "--episodes", "3", "--ir", "none"])
    return out


def _copy_run(run, dest):
    shutil.copytree(run, dest)
    return dest


def _sweep(root, run):
    """A one-run sweep (plain DQN, seed 0) made of ``run``'s files."""
    settings = PendulumSettings(episodes=3, seeds=1, irs=(), include_dqn=True)
    root.mkdir(parents=True)
    (root / "settings.json").write_text(json.dumps(settings.to_dict()))
    seed0 = root / "runs" / "dqn" / "seed0"
    seed0.mkdir(parents=True)
    for name in ("episodes.csv", "summary.json"):
        shutil.copy(run / name, seed0 / name)
    return root


def test_plot_bad_run_dirs(tmp_path, plain_run):
    _refused(["plot", tmp_path / "none"], tmp_path, "is not a directory; give a run directory")
    run = _copy_run(plain_run, tmp_path / "run")
    csv = run / "episodes.csv"
    lines = csv.read_text().splitlines()
    csv.write_text("episode,reward\n1,0\n")
    _refused(["plot", run], tmp_path, csv, "lacks the column(s) length, success")
    csv.write_text("\n".join([lines[0], lines[1].replace(",", ",x", 1), *lines[2:]]) + "\n")
    _refused(["plot", run], tmp_path, csv, "line 2, column reward: 'x")
    csv.write_text("\n".join(lines) + "\n")
    _refused(["plot", run, "--out", tmp_path / "fig.txt"], tmp_path, "--out", "valid suffixes: ")
    _refused(["plot", run, "--out", tmp_path], tmp_path, "is a directory; give a file name")
    _refused(["plot", run, "--out", csv / "f.png"], tmp_path, "is an existing file, not a dir")
    csv.unlink()
    _refused(["plot", run], tmp_path, "no episodes.csv at")
    assert "wrote" in _ok(["plot", str(plain_run), "--out", str(tmp_path / "f.svg")])
    assert (tmp_path / "f.svg").read_text().lstrip().startswith("<?xml")


@pytest.mark.parametrize(
    ("settings", "message"),
    [
        ("{broken", "settings.json is not valid JSON"),
        ('{"episodes": 3}', "settings.json is not a sweep's settings: missing key(s) seeds"),
        ("[]", "settings.json must hold a JSON object, not a list"),
        ('"dqn"', "settings.json must hold a JSON object, not a str"),
    ],
)
def test_plot_and_compare_a_sweep_with_corrupt_settings(tmp_path, plain_run, settings, message):
    sweep = _sweep(tmp_path / "sweep", plain_run)
    (sweep / "settings.json").write_text(settings)
    _refused(["plot", sweep], tmp_path, sweep / "settings.json", message)
    _refused(["compare", sweep, "--out", tmp_path / "cmp"], tmp_path, message)
    _refused(["reproduce", "trigger", "--sweep", sweep, "--out", tmp_path / "t"], tmp_path, message)
    _refused(["reproduce", "pendulum", "--out", sweep], tmp_path, sweep / "settings.json")


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        (lambda d: d.update(irs="10"), "'irs' must be a list of numbers, got '10'"),
        (lambda d: d.update(seeds=None), "'seeds' must be an integer, got None"),
        (lambda d: d["dqn"].update(gamma=2.0), "gamma must lie in (0, 1], got 2.0"),
        (lambda d: d.update(surprise=1), "unknown key(s) surprise"),
    ],
)
def test_plot_a_sweep_with_wrong_settings_types(tmp_path, plain_run, edit, message):
    sweep = _sweep(tmp_path / "sweep", plain_run)
    d = json.loads((sweep / "settings.json").read_text())
    edit(d)
    (sweep / "settings.json").write_text(json.dumps(d))
    _refused(["plot", sweep], tmp_path, sweep / "settings.json", message)


def test_plot_and_compare_sweeps_with_missing_or_corrupt_runs(tmp_path, plain_run):
    sweep = _sweep(tmp_path / "sweep", plain_run)
    _ok(["plot", str(sweep)])
    assert (sweep / "fig3.png").is_file()
    _refused(["plot", sweep, "--out", tmp_path / "f.png"], tmp_path, "--out is for a run dir")
    csv = sweep / "runs" / "dqn" / "seed0" / "episodes.csv"
    csv.write_bytes(b"\x00\xff\xfe binary")
    _refused(["plot", sweep], tmp_path, csv, "is not a text file")
    _refused(["compare", sweep, "--out", tmp_path / "cmp"], tmp_path, csv, "is not a text file")
    csv.unlink()
    _refused(["plot", sweep], tmp_path, "no episodes.csv at", csv)
    _refused(["compare", sweep, "--out", tmp_path / "cmp"], tmp_path, "no episodes.csv at", csv)
    (csv.parent / "summary.json").unlink()
    _refused(["plot", sweep], tmp_path, "no finished run in the sweep")
    (tmp_path / "file").write_text("x")
    _refused(["compare", sweep, "--out", tmp_path / "file"], tmp_path, "is an existing file")
    _refused(["compare", tmp_path / "nope", "--out", tmp_path / "c"], tmp_path, "not a sweep")


def test_reproduce_commands_refuse_bad_outs_and_settings(tmp_path):
    (tmp_path / "file").write_text("x")
    f = tmp_path / "file"
    _refused(["reproduce", "pendulum", "--out", f], tmp_path, "--out", "is an existing file")
    _refused(["reproduce", "pendulum", "--out", f / "s"], tmp_path, "lies below the file")
    _refused(["reproduce", "sensitivity", "--out", f], tmp_path, "is an existing file")
    _refused(["reproduce", "trigger", "--out", f / "t"], tmp_path, "lies below the file")
    _refused(["compare", tmp_path, "--out", f], tmp_path, "is an existing file")
    for args, message in [
        (["--n-demo-ini", "-1"], "n_demo_ini must be a finite number >= 0"),
        (["--no-dqn", "--seeds", "1", "--ir", "nan"], "ir must be a number >= 0"),
        (["--no-dqn", "--ir", "-0.5"], "ir must be a number >= 0 (or inf), got [-0.5]"),
    ]:
        _refused(["reproduce", "pendulum", "--out", tmp_path / "s", *args], tmp_path, message)
    _refused(["reproduce", "sensitivity", "--out", tmp_path / "s", "--ir", "-1"], tmp_path, "ir")
    sweep = tmp_path / "other"
    sweep.mkdir()
    (sweep / "settings.json").write_text(json.dumps(PendulumSettings().to_dict()))
    _refused(["reproduce", "pendulum", "--quick", "--out", sweep], tmp_path, "other settings")


def test_evaluate_bad_inputs(tmp_path, plain_run):
    run = _copy_run(plain_run, tmp_path / "run")
    _refused(["evaluate", tmp_path / "none"], tmp_path, "is not a directory; give a run dir")
    _refused(["evaluate", run, "--epsilon", "1.5"], tmp_path, "epsilon must lie in [0, 1]")
    _refused(["evaluate", run, "--env", "Nope-v0"], tmp_path, "unknown environment id 'Nope-v0'")
    _refused(
        ["evaluate", run, "--env", "Pendulum-v1"], tmp_path, "plays Discrete actions; Pendulum-v1"
    )
    _refused(
        ["evaluate", run, "--env", "MountainCar-v0"],
        tmp_path,
        run / "agent",
        "was trained with the observation space Box(",
        "give its --env",
    )


@pytest.mark.parametrize(
    ("name", "damage"),
    [
        ("latr.json", lambda p: p.write_text("{not json")),
        ("latr.json", lambda p: p.write_text('{"algorithm": "DQN"}')),
        ("model.zip", lambda p: p.write_bytes(p.read_bytes()[: len(p.read_bytes()) // 2])),
        ("model.zip", lambda p: p.unlink()),
    ],
)
def test_evaluate_a_corrupt_agent(tmp_path, plain_run, name, damage):
    run = _copy_run(plain_run, tmp_path / "run")
    damage(run / "agent" / name)
    _refused(["evaluate", run, "--episodes", "1"], tmp_path, run / "agent")


def test_expert_commands_refuse_bad_outs(tmp_path):
    for command in ("train", "record"):
        res = runner.invoke(app, ["expert", command, "--out", str(tmp_path)])
        assert res.exit_code == 2 and "is a directory; give a file name" in res.output, res.output
    assert _listing(tmp_path) == []


def test_policy_teacher_from_a_model_file(tmp_path):
    """``--teacher policy:MODEL.zip`` loads any SB3 model without unpickling, or says why not."""
    import zipfile

    from latr.teachers.recorded import default_pendulum_expert_path

    expert = default_pendulum_expert_path()
    out = tmp_path / "run"
    lean = ["--episodes", "5", "--ir", "inf", "--k", "1", "--m", "2"]
    text = _ok(["train", "--out", str(out), *lean, "--teacher", f"policy:{expert}"])
    assert "requests 1" in text
    (tmp_path / "bad").mkdir()
    root = tmp_path / "bad"
    args = ["train", "--out", root / "r", "--episodes", "2", "--teacher"]
    not_zip = root / "notes.zip"
    not_zip.write_text("not a model")
    _refused([*args, f"policy:{not_zip}"], root, str(not_zip), "not a readable zip archive")
    other = root / "other.zip"
    with zipfile.ZipFile(other, "w") as z:
        z.writestr("hello.txt", "no SB3 model here")
    _refused([*args, f"policy:{other}"], root, str(other), "not a Stable-Baselines3 model")
    broken = root / "broken.zip"
    with zipfile.ZipFile(expert) as src, zipfile.ZipFile(broken, "w") as z:
        for name in src.namelist():
            blob = src.read(name)
            z.writestr(name, blob[: len(blob) // 2] if name == "policy.pth" else blob)
    _refused([*args, f"policy:{broken}"], root, str(broken))
    _refused([*args, f"policy:{root / 'none.zip'}"], root, "none.zip is missing")


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["train", "--seed", "-1"], "Invalid value for '--seed'"),
        (["reproduce", "pendulum", "--workers", "0"], "Invalid value for '--workers'"),
        (["train"], "Missing option '--out'"),
        (["nope"], "No such command 'nope'"),
    ],
)
def test_the_latr_script_prints_usage_errors_on_one_line(tmp_path, args, message):
    """The entry point turns Typer's own usage errors into one ``error:`` line, exit 2."""
    import subprocess
    import sys

    out = [] if args in (["train"], ["nope"]) else ["--out", str(tmp_path / "o")]
    res = subprocess.run(
        [sys.executable, "-m", "latr.cli", *args, *out], capture_output=True, text=True
    )
    assert res.returncode == 2, res.stderr
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: ") and message in lines[0], lines
    assert not (tmp_path / "o").exists()
