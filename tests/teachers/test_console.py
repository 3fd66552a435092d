"""The terminal teacher, driven through a pseudo-terminal as a person would."""

import csv
import json
import sys
import time
from pathlib import Path

import pytest

from latr.core.teacher import TeachingError
from latr.teachers.console import ConsoleConfig, ConsoleTeacher, key_actions, parse_keys

pexpect = pytest.importorskip("pexpect", reason="pexpect drives the pseudo-terminal")
LATR = str(Path(sys.executable).with_name("latr"))


def test_keys_and_arrows_map_to_actions():
    assert key_actions(2) == {"0": 0, "1": 1, "a": 0, "d": 1}
    assert key_actions(4) == {"0": 0, "1": 1, "2": 2, "3": 3}
    assert parse_keys("a\x1b[Cd\x1b[Dq") == ["a", "d", "d", "a", "q"]
    assert parse_keys("\x1b[A\x1b[Bw") == ["up", "down", "w"]
    with pytest.raises(TeachingError, match="frame_seconds"):
        ConsoleConfig(frame_seconds=0)


def test_a_console_teacher_needs_a_terminal_and_few_actions(tmp_path):
    with open(tmp_path / "in.txt", "w+") as not_a_tty, pytest.raises(TeachingError, match="tty"):
        ConsoleTeacher("latr/SparseCartPole-v0", stdin=not_a_tty)
    with pytest.raises(TeachingError, match="at most 10"):
        ConsoleTeacher("Pendulum-v1")  # continuous actions


def _train(tmp_path, name):
    out = tmp_path / name
    args = ["train", "--out", str(out), "--episodes", "5", "--k", "1", "--m", "2", "--ir", "inf"]
    child = pexpect.spawn(
        LATR,
        [*args, "--teacher", "console:0.01"],
        encoding="utf-8",
        timeout=60,
        dimensions=(40, 200),
    )
    return out, child


def _teachings(out):
    with open(out / "teachings.csv", newline="") as f:
        return list(csv.DictReader(f))


def test_a_person_teaches_with_keys_and_accepts(tmp_path):
    out, child = _train(tmp_path, "accept")
    child.expect("robot: Help!")  # the request, at episode 4
    child.expect("Press Enter to start")
    child.sendline("")
    t_end = time.monotonic() + 1.0
    while time.monotonic() < t_end:  # a person tapping left and right
        child.send("d")
        time.sleep(0.03)
        child.send("\x1b[D")  # the left arrow
        time.sleep(0.03)
    child.expect(r"successful\? \[y/n\]")
    child.sendline("maybe")  # not an answer: asked again
    child.expect(r"successful\? \[y/n\]")
    child.sendline("y")
    child.expect("stored")
    child.expect(pexpect.EOF)
    child.close()
    assert child.exitstatus == 0, child.before
    rows = _teachings(out)
    assert [r["outcome"] for r in rows] == ["stored"] and int(rows[0]["transitions"]) > 5
    teacher = json.loads((out / "summary.json").read_text())["teacher"]
    assert teacher["class"] == "ConsoleTeacher"
    assert teacher["details"]["teachings"][0]["outcome"] == "stored"
    # the keys were logged as hidden actions, both of them used
    episodes = list(csv.DictReader(open(out / "episodes.csv", newline="")))
    assert episodes[3]["taught"] == "1" and episodes[3]["demo_accuracy"] != ""


@pytest.mark.parametrize(("answer", "keys"), [("n", ""), ("s", None)])
def test_a_rejected_or_skipped_teaching_stores_nothing(tmp_path, answer, keys):
    out, child = _train(tmp_path, f"no-{answer}")
    child.expect("Press Enter to start")
    if keys is None:  # skip before starting
        child.sendline("s")
        child.expect("skipped: nothing is stored")
    else:
        child.sendline("")
        child.send("q")  # stop at once
        child.expect(r"successful\? \[y/n\]")
        child.sendline(answer)
        child.expect("rejected: nothing is stored")
    child.expect(pexpect.EOF)
    child.close()
    assert child.exitstatus == 0, child.before
    assert [r["outcome"] for r in _teachings(out)] == ["failed"]
    assert json.loads((out / "summary.json").read_text())["taught"] == 0


@pytest.mark.parametrize(
    ("pace", "words"), [("0", "must lie in (0, 5]"), ("abc", "wants a number of seconds")]
)
def test_train_names_a_bad_console_pace(tmp_path, pace, words):
    from typer.testing import CliRunner

    from latr.cli import app

    args = ["train", "--out", str(tmp_path / "r"), "--teacher", f"console:{pace}"]
    res = CliRunner().invoke(app, [*args, "--episodes", "2"])
    assert res.exit_code == 2 and words in res.output, res.output
    assert not (tmp_path / "r").exists()


TOOL_SCRIPT = """
import numpy as np
from latr.teachers.console import ConsoleConfig, ConsoleTeacher
t = ConsoleTeacher("latr/Hacksaw-v0", ConsoleConfig(frame_seconds=0.03))
d = t.demonstrate(np.random.default_rng(0))
if d is None:
    print("RESULT none")
else:
    press = d.next_obs[40:, [16, 18]].mean(axis=0)
    print("RESULT stored", len(d.obs), len(d.hidden_actions), "press %.1f %.1f" % tuple(press))
"""


def test_the_hacksaw_is_taught_from_the_terminal_by_pushing_the_forearms():
    """Keys raise the push on each forearm; the wrists measure the resultant press."""
    child = pexpect.spawn(
        sys.executable,
        ["-c", TOOL_SCRIPT],
        encoding="utf-8",
        timeout=120,
        env={**__import__("os").environ, "MUJOCO_GL": "egl"},
    )
    child.expect("Push on the robot's forearms")
    child.expect("Press Enter")
    child.sendline("")
    child.expect("frame 1:")
    for _ in range(8):  # +40 N on each forearm, five newtons a press
        child.send("w")
        child.send("\x1b[A")
    child.expect("push right 40 N, left 40 N")
    child.expect("Was the teaching successful")
    child.sendline("y")
    child.expect(r"RESULT stored 80 80 press ([0-9.]+) ([0-9.]+)")
    right, left = float(child.match.group(1)), float(child.match.group(2))
    assert right > 11.0 and left > 11.0  # about 7.6 N without a push, 14 N at 40 N
    child.expect(pexpect.EOF)
