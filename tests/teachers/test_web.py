"""The browser teaching console: its state machine, its protocol over a real server, its safety."""

import json
import logging
import threading
import time
import urllib.request

import numpy as np
import pytest

from latr.core.teacher import TeachingError
from latr.teachers.web import (
    COMMANDS,
    PHASES,
    TeachingSession,
    WebConfig,
    WebTeacher,
    draw_cartpole,
    key_controls,
    training_view,
)

ENV = "latr/SparseCartPole-v0"
websockets_client = pytest.importorskip("websockets.sync.client", reason="the test's browser")


# ---- the state machine, no server -------------------------------------------------------
def _session(phase: str) -> TeachingSession:
    s = TeachingSession(key_controls(2), WebConfig())
    if phase != "training":
        s.open_request(4)
    if phase in ("teaching", "judging"):
        assert s.handle({"type": "start"}).ok
    if phase == "judging":
        s.set_phase("judging", "was it good?")
    assert s.phase == phase
    return s


def _fields(s: TeachingSession) -> dict:
    return {**s.view(), "stop": s.stop_requested, "decision": s.decision, "version": s.version}


@pytest.mark.parametrize("phase", PHASES)
@pytest.mark.parametrize("command", sorted(COMMANDS))
def test_a_command_that_does_not_fit_the_phase_is_refused_and_changes_nothing(phase, command):
    s = _session(phase)
    before = _fields(s)
    reply = s.handle(json.dumps({"type": command, "action": 1}))
    if phase in COMMANDS[command]:
        assert reply.ok, reply
        assert _fields(s) != before
    else:
        assert not reply.ok
        assert f"{command!r} refused" in reply.message and "nothing changed" in reply.message
        assert _fields(s) == before


@pytest.mark.parametrize(
    ("raw", "words"),
    [
        ("{start", "not JSON"),
        (b"\xff\xfe", "not JSON"),
        ("[1, 2]", "JSON object"),
        ('{"type": 3}', "JSON object"),
        ('{"type": "fly"}', "unknown command 'fly'"),
        ('{"type": "action"}', "unknown action None"),
        ('{"type": "action", "action": 2}', "unknown action 2"),
        ('{"type": "action", "action": -1}', "unknown action -1"),
        ('{"type": "action", "action": true}', "unknown action True"),
        ('{"type": "action", "action": "1"}', "unknown action '1'"),
        ('{"type": "action", "action": 1.0}', "unknown action 1.0"),
    ],
)
def test_malformed_commands_and_unknown_actions_are_refused(raw, words):
    s = _session("teaching")
    before = _fields(s)
    reply = s.handle(raw)
    assert not reply.ok and words in reply.message, reply.message
    assert _fields(s) == before


def test_a_whole_teaching_goes_through_the_phases_in_order():
    s = _session("training")
    s.open_request(4)
    assert s.view()["valid"] == ["start", "reject"]
    assert s.handle('{"type": "start"}').ok and s.phase == "teaching"
    assert s.handle('{"type": "action", "action": 1}').ok and s.action == 1
    assert s.handle('{"type": "stop"}').ok and s.stop_requested
    s.set_phase("judging", "")
    assert s.handle('{"type": "accept"}').ok and s.decision == "accept"
    # a new request forgets the last one's choices
    s.open_request(9)
    assert (s.phase, s.action, s.stop_requested, s.decision) == ("requested", 0, False, None)
    assert s.request_id == 2


def test_waiting_without_a_browser_is_abandoned_after_the_timeout():
    s = TeachingSession(key_controls(2), WebConfig(abandon_seconds=0.2))
    s.open_request(1)
    t0 = time.monotonic()
    assert s.wait(lambda: s.phase == "teaching") == "abandoned"
    assert 0.19 <= time.monotonic() - t0 < 2.0
    s.connect()  # a browser is there: no abandonment, the wait ends at its own time
    assert s.wait(lambda: False, until=time.monotonic() + 0.3) == "time"


def test_keys_config_and_the_drawn_scene():
    assert [(c.key, c.action) for c in key_controls(2)][:2] == [("ArrowLeft", 0), ("ArrowRight", 1)]
    assert [c.key for c in key_controls(3)] == ["0", "1", "2"]
    for bad in ({"frame_seconds": 0}, {"port": 70000}, {"abandon_seconds": 0}, {"max_frames": 0}):
        with pytest.raises(TeachingError, match=next(iter(bad))):
            WebConfig(**bad)
    pole = np.array([202, 152, 101])

    def pole_columns(theta):
        img = draw_cartpole(np.array([0.0, 0.0, theta, 0.0]))
        _, xs = np.nonzero(np.all(img == pole, axis=-1))
        return xs

    centre = draw_cartpole(np.zeros(4)).shape[1] / 2
    assert pole_columns(0.15).mean() > centre + 5  # leans right for a positive angle
    assert pole_columns(-0.15).mean() < centre - 5
    assert abs(pole_columns(0.0).mean() - centre) < 3


def test_the_dashboard_shows_a_learners_trigger_and_teachings():
    import gymnasium as gym

    import latr.envs
    from latr.core.trigger import window_means
    from latr.learners.sb3 import LATRDQN, LATRConfig, learn_episodes
    from latr.teachers.recorded import default_pendulum_teacher

    env = gym.make(ENV)
    cfg = LATRConfig(window=1, improve_threshold=float("inf"), interval=2, seed=0)
    model = LATRDQN("MlpPolicy", env, latr_config=cfg, teacher=default_pendulum_teacher(), seed=0)
    learn_episodes(model, 5)
    view = json.loads(json.dumps(training_view(model)))  # JSON as sent
    latr = model.latr
    assert view["episode"] == 6 and view["rewards"] == latr.episode_rewards
    recent, past = window_means(latr.episode_rewards, 1)
    assert (view["trigger"]["recent"], view["trigger"]["past"]) == (recent, past)
    assert view["trigger"]["ir"] == "inf" and view["trigger"]["next_check"] == 8
    assert view["n_demo"] == latr.n_demo and view["demo_transitions"] == len(latr.demo_buffer)
    assert [t["episode"] for t in view["teachings"]] == [4] and view["requests"] == 1
    assert view["estimator"]["kind"] == "accuracy"
    assert view["estimator"]["demo_accuracy"] == latr.history[-1].demo_accuracy
    assert training_view(object()) == {"type": "training", "latr": False}


# ---- the protocol over a real server ----------------------------------------------------
@pytest.fixture
def teacher():
    t = WebTeacher(ENV, WebConfig(frame_seconds=0.02, port=0, abandon_seconds=0.5))
    yield t
    t.close()


class Page:
    """A websocket client that keeps what the server pushed."""

    def __init__(self, url: str) -> None:
        self._connection = websockets_client.connect(url.replace("http://", "ws://") + "ws")
        self.ws = self._connection.__enter__()

    def close(self) -> None:
        self._connection.__exit__(None, None, None)

    def send(self, command) -> None:
        self.ws.send(command if isinstance(command, str) else json.dumps(command))

    def until(self, pred, timeout: float = 10.0) -> dict:
        t_end = time.monotonic() + timeout
        while time.monotonic() < t_end:
            m = json.loads(self.ws.recv(timeout=max(0.01, t_end - time.monotonic())))
            if pred(m):
                return m
        raise AssertionError("the server did not send it in time")

    def phase(self, phase: str) -> dict:
        return self.until(lambda m: m["type"] == "session" and m["phase"] == phase)

    def reply(self) -> dict:
        return self.until(lambda m: m["type"] in ("ok", "error"))


def _teach_in_thread(teacher):
    out: dict = {}
    th = threading.Thread(
        target=lambda: out.setdefault("demo", teacher.demonstrate(np.random.default_rng(0)))
    )
    th.start()
    return th, out


def test_a_teaching_over_the_websocket_stores_the_states_and_logs_the_keys(teacher):
    page = Page(teacher.url)
    page.phase("training")
    th, out = _teach_in_thread(teacher)
    page.phase("requested")
    page.send({"type": "accept"})
    assert "refused" in page.reply()["message"]
    page.send({"type": "start"})
    assert page.reply()["type"] == "ok"
    page.send({"type": "start"})  # a second start
    assert "a teaching is in progress" in page.reply()["message"]
    frame = page.until(lambda m: m["type"] == "frame")
    assert frame["image"].startswith("data:image/png;base64,")
    page.until(lambda m: m["type"] == "session" and m["frame"] >= 1)  # a frame stepped on 0
    page.send({"type": "action", "action": 1})
    assert page.reply()["type"] == "ok"
    page.phase("judging")
    page.send({"type": "accept"})
    page.phase("training")
    th.join(5)
    demo = out["demo"]
    log = teacher.log[-1]
    assert demo is not None and demo.source == "web" and log["outcome"] == "stored"
    assert len(demo) == log["frames"] == sum(log["keys"])
    assert demo.hidden_actions[0] == 0 and demo.hidden_actions[-1] == 1  # the key's effect
    assert np.array_equal(np.bincount(demo.hidden_actions, minlength=2), log["keys"])
    assert demo.terminated[-1] or demo.truncated[-1]
    with urllib.request.urlopen(teacher.url + "state") as r:
        state = json.loads(r.read())
    assert state["session"]["phase"] == "training" and state["training"]["latr"] is False
    page.close()


def test_closing_the_browser_mid_teaching_waits_then_records_a_rejection(teacher):
    page = Page(teacher.url)
    th, out = _teach_in_thread(teacher)
    page.phase("requested")
    page.send({"type": "start"})
    page.until(lambda m: m["type"] == "frame")
    page.close()  # the browser goes away mid-teaching
    t0 = time.monotonic()
    th.join(10)
    assert not th.is_alive() and out["demo"] is None
    assert time.monotonic() - t0 >= 0.4  # training waited for the person first
    assert teacher.log[-1]["outcome"] == "abandoned"
    assert teacher.session.phase == "training"


def test_a_teaching_pauses_while_no_browser_is_connected_and_goes_on_after():
    teacher = WebTeacher(ENV, WebConfig(frame_seconds=0.05, port=0, abandon_seconds=2.0))
    page = Page(teacher.url)
    th, out = _teach_in_thread(teacher)
    page.phase("requested")
    page.send({"type": "start"})
    page.until(lambda m: m["type"] == "frame")
    page.close()
    time.sleep(0.05)
    paused_at = teacher.session.frame
    time.sleep(0.4)  # 8 frames' time, within the 2 s timeout
    assert teacher.session.frame == paused_at and teacher.session.phase == "teaching"
    page = Page(teacher.url)  # the person is back
    page.until(lambda m: m["type"] == "session" and m["frame"] > paused_at)
    page.send({"type": "stop"})
    page.phase("judging")
    page.send({"type": "accept"})
    th.join(10)
    page.close()
    teacher.close()
    assert out["demo"] is not None and teacher.log[-1]["outcome"] == "stored"
    assert len(out["demo"]) > paused_at


def test_a_request_nobody_answers_and_a_declined_one_store_nothing(teacher):
    th, out = _teach_in_thread(teacher)  # no browser at all
    th.join(10)
    assert out["demo"] is None and teacher.log[-1]["outcome"] == "abandoned"
    page = Page(teacher.url)
    th, out = _teach_in_thread(teacher)
    page.phase("requested")
    page.send({"type": "reject"})
    th.join(10)
    assert out["demo"] is None and teacher.log[-1]["outcome"] == "declined"
    page.close()


def test_the_console_binds_locally_unless_told_and_names_a_busy_port(teacher, caplog):
    port = teacher.app.port
    with pytest.raises(TeachingError, match=f"cannot listen on 127.0.0.1:{port}"):
        WebTeacher(ENV, WebConfig(port=port))
    with caplog.at_level(logging.WARNING, logger="latr.teachers.web"):
        other = WebTeacher(ENV, WebConfig(host="0.0.0.0", port=0))
    other.close()
    assert "anyone who can reach port" in caplog.text
    with pytest.raises(TeachingError, match="at most 10 choices"):
        WebTeacher("Pendulum-v1", WebConfig(port=0))  # a Box action space


def test_a_tool_is_taught_by_nudging_the_push_on_a_forearm():
    from latr.envs.tools.hacksaw import HacksawConfig
    from latr.teachers.kinesthetic import PRESS_FEATURES, hidden_actions

    config = HacksawConfig(n_frames=12)
    web = WebConfig(frame_seconds=0.005, port=0, abandon_seconds=5, image_size=(160, 90))
    teacher = WebTeacher("latr/Hacksaw-v0", web, env_kwargs={"config": config})
    try:
        assert [c.key for c in teacher.session.controls] == ["ArrowUp", "ArrowDown", "w", "s"]
        page = Page(teacher.url)
        th, out = _teach_in_thread(teacher)
        page.phase("requested")
        page.send({"type": "start"})
        page.phase("teaching")
        for _ in range(8):  # the right hand presses 8 x 5 N = 40 N harder
            page.send({"type": "action", "action": 0})
        page.send({"type": "action", "action": 4})  # no such nudge
        page.until(lambda m: m["type"] == "error" and "unknown action 4" in m["message"])
        page.until(lambda m: m["type"] == "frame")
        page.phase("judging")
        page.send({"type": "accept"})
        th.join(30)
        page.close()
    finally:
        teacher.close()
    demo = out["demo"]
    assert demo is not None and len(demo) == 12 and teacher.log[-1]["keys"] == [8, 0, 0, 0]
    press = np.vstack([demo.obs[:1], demo.next_obs])[:, list(PRESS_FEATURES)]
    right, left = press[-4:].mean(axis=0)
    assert right > left + 3.0, (right, left)  # the wrist measures the push's resultant
    # the hidden actions follow the realised press, as the kinesthetic teacher's do
    assert np.array_equal(
        demo.hidden_actions, hidden_actions(press, config.action_steps, config.target_limits)
    )


@pytest.mark.parametrize(
    ("spec", "words"), [("web:0", "must lie in (0, 5]"), ("web:abc", "wants a number of seconds")]
)
def test_train_names_a_bad_web_pace(tmp_path, spec, words):
    from typer.testing import CliRunner

    from latr.cli import app

    args = ["train", "--out", str(tmp_path / "r"), "--teacher", spec, "--web-port", "0"]
    res = CliRunner().invoke(app, [*args, "--episodes", "2"])
    assert res.exit_code == 2 and words in res.output, res.output
    assert not (tmp_path / "r").exists()
