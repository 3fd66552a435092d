"""A person teaching in the browser: the live teaching console (``latr train --teacher web``).

A small web app (Starlette, served by uvicorn in a background thread of the training process)
shows while training runs: the learning curve, the reward-trend test's current R_{k;0},
R_{2k;k}, their ratio and ir (Algorithm 2), N_demo (Algorithm 3), the action estimator's
accuracy (Algorithm 4) and the teaching history. When LATR asks, the page shows the request
prominently; the person presses Start, drives the environment with the keyboard while the scene
is rendered live (images over the websocket: the pendulum drawn as PNG, a tool's humanoid by
MuJoCo's offscreen rendering as JPEG), at a human pace of one frame per ``frame_seconds``,
presses Stop (or the episode ends), and answers Accept or Reject (paper
IV-B-2: "an interface to input whether the teaching was successful"). A rejected teaching is
not stored.

The learner receives the states only: the keys go to ``Demonstration.hidden_actions`` (to score
the action estimator, ``estimator/demo_accuracy``), never to learning. On the humanoid's tools
the keys nudge each hand's push on its forearm instead (:class:`WebTeacher`). The teaching runs
in the teacher's own environment, made from the learner's id.

The protocol
------------
The page and the server talk JSON over the websocket ``/ws``. The browser sends commands
``{"type": T, ...}``; which are valid depends on the phase of the console:

=============  =====================================  ====================================
phase          what happens                           valid commands
=============  =====================================  ====================================
``training``   LATR learns; no request is open        (none)
``requested``  the robot asks for a teaching          ``start``, ``reject`` (do not teach)
``teaching``   the simulation runs at a human pace    ``action`` (``"action": i``), ``stop``
``judging``    the teaching ended; was it good?       ``accept``, ``reject``
=============  =====================================  ====================================

Every command is answered ``{"type": "ok", ...}`` or ``{"type": "error", "message": ...}``; a
refused command (malformed JSON, an unknown type, an action outside the action space, a command
that does not fit the phase: an accept with no teaching finished, a second start) changes
nothing. The server pushes ``{"type": "session", ...}`` (the phase and the teaching's
progress), ``{"type": "frame", "image": "data:image/png;base64,..."}`` (or ``image/jpeg``) and
``{"type": "training", ...}`` (the dashboard) whenever they change. ``GET /state`` returns the
session and the dashboard as one JSON object.

Safety
------
The server binds to 127.0.0.1 unless another host is asked for (then it warns: anyone who can
reach the port can teach). While a request is open and no browser is connected, the training
waits; a teaching in progress pauses. After ``abandon_seconds`` without a browser the request is
closed as a rejected teaching (``"abandoned"`` in the teacher's log): nothing is stored, and
training goes on. A demonstration is assembled only after Accept, from the whole teaching, so a
teaching is stored whole or not at all.
"""

from __future__ import annotations

import asyncio
import base64
import contextlib
import io
import json
import logging
import math
import socket
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, NamedTuple, cast

import gymnasium as gym
import numpy as np

from latr.core.teacher import Demonstration, TeachingError
from latr.teachers.console import MAX_ACTIONS, check_pacing, teaching_summary
from latr.teachers.speech import Speaker

logger = logging.getLogger(__name__)

PHASES = ("training", "requested", "teaching", "judging")
"""The phases of the console (module docstring)."""

COMMANDS: dict[str, tuple[str, ...]] = {
    "start": ("requested",),
    "action": ("teaching",),
    "stop": ("teaching",),
    "accept": ("judging",),
    "reject": ("requested", "judging"),
}
"""Each command the browser may send and the phases in which it is valid."""

OUTCOMES = ("stored", "rejected", "declined", "abandoned", "empty")
"""How a request ends: stored (accepted), rejected (after teaching), declined (Reject before
Start), abandoned (no browser for ``abandon_seconds``), empty (stopped before the first
frame). Only ``stored`` gives a demonstration."""

LOCAL_HOSTS = ("127.0.0.1", "localhost", "::1")
"""Hosts that only this machine can reach."""


@dataclass(frozen=True)
class WebConfig:
    """How the browser console serves and paces a teaching."""

    frame_seconds: float = 0.1
    """Wall time of one frame [s]: the simulation at a human pace (10 frames a second; the
    pendulum's own frame is 0.02 s)."""
    max_frames: int = 1000
    """Longest teaching [frames] (the environment's own limit ends it earlier)."""
    host: str = "127.0.0.1"
    """Address the server binds to; anything but this machine's own is warned about."""
    port: int = 8765
    """TCP port; 0 takes any free one (see :attr:`WebTeacher.url`)."""
    abandon_seconds: float = 60.0
    """With a request open and no browser connected this long [s], the request is closed as a
    rejected teaching."""
    refresh_seconds: float = 0.5
    """How often the dashboard is recomputed from the learner [s]."""
    request: str = "Help!"
    """What the robot asks."""
    push_step: float = 5.0
    """Tools: one key press changes a hand's push on its forearm by this much [N]."""
    push_limits: tuple[float, float] = (-40.0, 80.0)
    """Tools: the push per forearm stays within these [N] (down positive; negative lifts)."""
    image_size: tuple[int, int] = (480, 270)
    """Tools: width and height of the rendered scene [px]."""

    def __post_init__(self) -> None:
        check_pacing(self)
        if not (isinstance(self.port, int) and 0 <= self.port <= 65535):
            raise TeachingError(f"WebConfig.port must be an int in [0, 65535], got {self.port!r}")
        if not self.abandon_seconds > 0:
            raise TeachingError(
                f"WebConfig.abandon_seconds must be > 0 s, got {self.abandon_seconds!r}"
            )
        if not self.refresh_seconds > 0:
            raise TeachingError(
                f"WebConfig.refresh_seconds must be > 0 s, got {self.refresh_seconds!r}"
            )


class Control(NamedTuple):
    """A key of the page and the command it sends."""

    key: str
    """``KeyboardEvent.key`` of the browser (``"ArrowLeft"``, ``"a"``, ``"3"``)."""
    label: str
    """What it does, for the page's key help."""
    action: int
    """The action it chooses."""


def key_controls(n: int) -> list[Control]:
    """The keys that choose each of ``n`` discrete actions (arrows and a/d for two)."""
    if n == 2:
        return [
            Control("ArrowLeft", "push left", 0),
            Control("ArrowRight", "push right", 1),
            Control("a", "push left", 0),
            Control("d", "push right", 1),
        ]
    return [Control(str(i), f"action {i}", i) for i in range(n)]


NUDGES = ((0, +1), (0, -1), (1, +1), (1, -1))
"""The tools' nudges by index: (hand, sign), hand 0 = right, 1 = left; +1 presses harder."""


def nudge_controls(step: float) -> list[Control]:
    """The keys that nudge each hand's push on the forearm by ``step`` [N] (the tools)."""
    return [
        Control("ArrowUp", f"right hand: press {step:g} N harder", 0),
        Control("ArrowDown", f"right hand: press {step:g} N softer", 1),
        Control("w", f"left hand: press {step:g} N harder", 2),
        Control("s", f"left hand: press {step:g} N softer", 3),
    ]


class Reply(NamedTuple):
    """The answer to one command."""

    ok: bool
    message: str

    def to_json(self, command: str | None) -> dict[str, Any]:
        """The message sent back to the browser."""
        return {"type": "ok" if self.ok else "error", "command": command, "message": self.message}


class TeachingSession:
    """The console's state machine, shared by the training thread and the web server.

    The server calls :meth:`handle` with each command and :meth:`connect` / :meth:`disconnect`;
    the training thread opens a request, waits for commands (:meth:`wait`) and reads the chosen
    action. One lock guards every field; a condition wakes the training thread.

    Args:
        controls: the keys of the page; their actions are ``0 .. n - 1``.
        config: the console's settings.
        clock: monotonic time [s] (the default: :func:`time.monotonic`).
    """

    def __init__(
        self,
        controls: list[Control],
        config: WebConfig,
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        self.controls = list(controls)
        self.n_actions = len({c.action for c in self.controls})
        if sorted({c.action for c in self.controls}) != list(range(self.n_actions)):
            raise TeachingError("the controls' actions must be 0 .. n - 1")
        self.config = config
        self.clock = clock
        self.presses: list[int] = []  # the actions chosen since the last frame took them
        self.detail = ""
        self.key_hint = "no key: the last action again"
        self._cond = threading.Condition()
        self.phase = "training"
        self.request_id = 0
        self.action = 0
        self.stop_requested = False
        self.decision: str | None = None  # "accept" or "reject" once given
        self.clients = 0
        self._alone_since = clock()
        self.frame = 0
        self.reward = 0.0
        self.episode: int | None = None
        self.message = "training; the robot has not asked yet"
        self.version = 0
        self.image: str | None = None  # data URL of the latest frame
        self.image_version = 0

    # ---- the browser's side -------------------------------------------------------------
    def handle(self, raw: str | bytes | dict[str, Any]) -> Reply:
        """Apply one command; a refused one changes nothing (module docstring)."""
        if isinstance(raw, dict):
            msg: Any = raw
        else:
            try:
                msg = json.loads(raw)
            except (ValueError, UnicodeDecodeError) as err:
                return Reply(False, f"malformed command (not JSON: {err}); nothing changed")
        if not isinstance(msg, dict) or not isinstance(msg.get("type"), str):
            return Reply(False, 'a command is a JSON object {"type": ...}; nothing changed')
        kind = msg["type"]
        if kind not in COMMANDS:
            return Reply(
                False, f"unknown command {kind!r}; valid: {', '.join(COMMANDS)}; nothing changed"
            )
        with self._cond:
            if self.phase not in COMMANDS[kind]:
                return Reply(False, self._misfit(kind))
            if kind == "action":
                a = msg.get("action")
                if isinstance(a, bool) or not isinstance(a, int) or not 0 <= a < self.n_actions:
                    return Reply(
                        False,
                        f"unknown action {a!r}: this environment has actions 0..."
                        f"{self.n_actions - 1}; nothing changed",
                    )
                self.action = a
                self.presses.append(a)
                reply = Reply(True, f"action {a}")
            elif kind == "start":
                self.phase = "teaching"
                self.message = "teaching: drive with the keys, Stop to end"
                reply = Reply(True, "teaching started")
            elif kind == "stop":
                self.stop_requested = True
                reply = Reply(True, "stopping after this frame")
            else:  # accept / reject
                self.decision = kind
                reply = Reply(True, f"{kind}ed")
            self._changed()
        return reply

    def _misfit(self, kind: str) -> str:
        why = {
            "training": "no teaching request is open",
            "requested": "the teaching has not started (press Start first)",
            "teaching": "a teaching is in progress",
            "judging": "the teaching has ended and waits for Accept or Reject",
        }[self.phase]
        valid = [k for k, phases in COMMANDS.items() if self.phase in phases]
        return f"{kind!r} refused: {why}; valid now: {', '.join(valid) or 'none'}; nothing changed"

    def connect(self) -> None:
        """A browser connected."""
        with self._cond:
            self.clients += 1
            self._cond.notify_all()

    def disconnect(self) -> None:
        """A browser went away."""
        with self._cond:
            self.clients = max(0, self.clients - 1)
            if self.clients == 0:
                self._alone_since = self.clock()
            self._cond.notify_all()

    def view(self) -> dict[str, Any]:
        """The session as the page shows it."""
        with self._cond:
            return {
                "type": "session",
                "phase": self.phase,
                "request_id": self.request_id,
                "request": self.config.request,
                "episode": self.episode,
                "frame": self.frame,
                "action": self.action,
                "reward": self.reward,
                "detail": self.detail,
                "message": self.message,
                "frame_seconds": self.config.frame_seconds,
                "controls": [c._asdict() for c in self.controls],
                "key_hint": self.key_hint,
                "valid": [k for k, phases in COMMANDS.items() if self.phase in phases],
            }

    # ---- the training thread's side -----------------------------------------------------
    def _changed(self) -> None:
        self.version += 1
        self._cond.notify_all()

    def open_request(self, episode: int | None) -> None:
        """The robot asks: a new request (phase ``requested``)."""
        with self._cond:
            self.phase = "requested"
            self.request_id += 1
            self.episode = episode
            self.action = 0
            self.stop_requested = False
            self.decision = None
            self.presses = []
            self.detail = ""
            self.frame, self.reward = 0, 0.0
            self.message = f"the robot asks: {self.config.request} Press Start to teach."
            if self.clients == 0:
                self._alone_since = self.clock()
            self._changed()

    def set_phase(self, phase: str, message: str) -> None:
        """Move to ``phase`` (the training thread's own transitions)."""
        with self._cond:
            self.phase = phase
            self.message = message
            self._changed()

    def take_presses(self) -> list[int]:
        """The actions the person chose since the last call (oldest first)."""
        with self._cond:
            out, self.presses = self.presses, []
            return out

    def progress(self, frame: int, reward: float, image: str | None, detail: str = "") -> None:
        """The teaching's newest frame (``detail``: a line of the teaching's own numbers)."""
        with self._cond:
            self.frame, self.reward, self.detail = frame, reward, detail
            if image is not None:
                self.image = image
                self.image_version += 1
            self._changed()

    def wait(self, done: Callable[[], bool], until: float | None = None) -> str:
        """Block until ``done()`` (``"done"``), the time ``until`` (``"time"``) or abandonment.

        Abandonment (``"abandoned"``): no browser connected for ``abandon_seconds``. ``done`` is
        called under the session's lock.
        """
        limit = self.config.abandon_seconds
        with self._cond:
            while True:
                if done():
                    return "done"
                now = self.clock()
                left = [] if until is None else [until - now]
                if self.clients == 0:
                    alone = now - self._alone_since
                    if alone >= limit:
                        return "abandoned"
                    left.append(limit - alone)
                if until is not None and now >= until:
                    return "time"
                self._cond.wait(max(1e-3, min(left)) if left else None)


# ---- rendering ---------------------------------------------------------------------------
def png_data_url(rgb: np.ndarray, jpeg: bool = False) -> str:
    """An RGB image ``[H, W, 3]`` (uint8) as a PNG (or JPEG: rendered scenes) data URL."""
    from PIL import Image

    buf = io.BytesIO()
    image = Image.fromarray(np.ascontiguousarray(rgb, dtype=np.uint8))
    kind = "jpeg" if jpeg else "png"
    image.save(buf, format=kind.upper(), **({"quality": 85} if jpeg else {}))
    return f"data:image/{kind};base64," + base64.b64encode(buf.getvalue()).decode("ascii")


def draw_cartpole(
    obs: np.ndarray,
    x_threshold: float = 2.4,
    pole_half_length: float = 0.5,
    size: tuple[int, int] = (480, 270),
) -> np.ndarray:
    """The cart-pole of state ``obs = (x, x_dot, theta, theta_dot)`` as an RGB image ``[H, W, 3]``.

    Drawn with Pillow (no display needed): the track spans ±``x_threshold`` [m]; the pole,
    ``2 * pole_half_length`` [m] long, leans right for a positive angle, as in Gymnasium's
    cart-pole.
    """
    from PIL import Image, ImageDraw

    w, h = size
    scale = w / (2.4 * x_threshold)  # [px/m], a margin beyond the track's ends
    img = Image.new("RGB", size, (250, 250, 247))
    d = ImageDraw.Draw(img)
    track_y = int(h * 0.72)
    left, right = w / 2 - x_threshold * scale, w / 2 + x_threshold * scale
    d.line([(left, track_y), (right, track_y)], fill=(60, 60, 60), width=2)
    for end in (left, right):
        d.line([(end, track_y - 10), (end, track_y + 10)], fill=(200, 60, 60), width=3)
    x, theta = float(obs[0]), float(obs[2])
    cx = w / 2 + x * scale
    cw, ch = 50, 28
    d.rectangle([cx - cw / 2, track_y - ch, cx + cw / 2, track_y], fill=(40, 40, 40))
    pivot = (cx, track_y - ch * 0.8)
    length = 2 * pole_half_length * scale * 1.6  # drawn longer than to scale, to be seen
    tip = (pivot[0] + length * math.sin(theta), pivot[1] - length * math.cos(theta))
    fallen = abs(theta) > 0.2095
    d.line([pivot, tip], fill=(200, 60, 60) if fallen else (202, 152, 101), width=10)
    r = 5
    d.ellipse([pivot[0] - r, pivot[1] - r, pivot[0] + r, pivot[1] + r], fill=(129, 132, 203))
    return np.asarray(img)


def draw_pushes(
    push: np.ndarray,
    press: np.ndarray,
    limits: tuple[float, float] = (-40.0, 80.0),
    size: tuple[int, int] = (480, 270),
) -> np.ndarray:
    """A tool teaching without its rendered scene: each hand's push and wrist press as bars.

    Args:
        push: the person's push on the (right, left) forearm, down positive ``[2]`` [N].
        press: the measured wrist press of the (right, left) hand ``[2]`` [N].
        limits: the push's range [N] (the bars' scale; the press is drawn on the same scale).
        size: width and height [px].

    Returns:
        An RGB image ``[H, W, 3]``.
    """
    from PIL import Image, ImageDraw

    w, h = size
    img = Image.new("RGB", size, (250, 250, 247))
    d = ImageDraw.Draw(img)
    lo, hi = limits
    top, bottom = 30, h - 30
    zero = bottom - (0 - lo) / (hi - lo) * (bottom - top)

    def y(v: float) -> float:
        return zero - float(np.clip(v, lo, hi)) / (hi - lo) * (bottom - top)

    d.line([(20, zero), (w - 20, zero)], fill=(120, 120, 120), width=1)
    for i, (name, x0) in enumerate((("right", w * 0.15), ("left", w * 0.58))):
        d.text((x0, 8), f"{name} hand", fill=(30, 30, 30))
        d.rectangle([x0, y(push[i]), x0 + 60, zero], fill=(202, 152, 101))
        d.rectangle([x0 + 80, y(press[i]), x0 + 140, zero], fill=(46, 111, 139))
        d.text((x0, bottom + 6), f"push {push[i]:.0f} N", fill=(120, 80, 40))
        d.text((x0 + 80, bottom + 6), f"press {press[i]:.1f} N", fill=(30, 70, 90))
    return np.asarray(img)


def scene_image(env: gym.Env, obs: np.ndarray) -> str | None:
    """The scene of ``env`` in state ``obs`` as a data URL, or None if it cannot be drawn.

    Cart-poles are drawn from the state; any other environment made with
    ``render_mode="rgb_array"`` is rendered by itself.
    """
    from gymnasium.envs.classic_control.cartpole import CartPoleEnv

    base = env.unwrapped
    if isinstance(base, CartPoleEnv):
        return png_data_url(draw_cartpole(obs, base.x_threshold, base.length))
    if getattr(env, "render_mode", None) == "rgb_array":
        frame = env.render()
        if isinstance(frame, np.ndarray) and frame.ndim == 3:
            return png_data_url(frame[..., :3], jpeg=True)
    return None


# ---- the dashboard -----------------------------------------------------------------------
def _num(x: Any) -> float | str | None:
    """A number for JSON: NaN -> None, ±inf -> "inf" / "-inf"."""
    if x is None:
        return None
    v = float(x)
    if math.isnan(v):
        return None
    if math.isinf(v):
        return "inf" if v > 0 else "-inf"
    return v


def training_view(model: Any) -> dict[str, Any]:
    """The dashboard of a LATR model (``model.latr``): curve, trigger, N_demo, estimator, log.

    Reads the learner's lists by copying them, so it may run beside training in another
    thread. A model without LATR gives an empty dashboard.
    """
    from latr.core.trigger import improvement_ratio, window_means

    latr = getattr(model, "latr", None)
    if latr is None:
        return {"type": "training", "latr": False}
    trig = latr.trigger
    rewards = [float(r) for r in list(latr.episode_rewards)]
    history = list(latr.history)
    events = list(latr.events)
    means = window_means(rewards, trig.window)
    ratio = None if means is None else improvement_ratio(means[0], means[1], trig.rule)
    last = history[-1] if history else None
    interval = trig.interval
    next_check = (int(latr.episode) // interval + 1) * interval  # the next e with e % m == 0
    return {
        "type": "training",
        "latr": True,
        "episode": int(latr.episode),
        "rewards": rewards,
        "success": [None if h.success is None else int(h.success) for h in history],
        "trigger": {
            "k": trig.window,
            "m": interval,
            "ir": _num(trig.improve_threshold),
            "rule": trig.rule,
            "strict": trig.strict,
            "recent": None if means is None else _num(means[0]),
            "past": None if means is None else _num(means[1]),
            "ratio": _num(ratio),
            "next_check": next_check,
        },
        "n_demo": int(latr.n_demo),
        "demo_transitions": len(latr.demo_buffer),
        "estimator": {
            "kind": "accuracy" if latr.estimator.discrete else "r2",
            "score": _num(latr.last_fit.score),
            "demo_accuracy": None if last is None else _num(last.demo_accuracy),
        },
        "requests": len(events),
        "taught": sum(ev.outcome == "stored" for ev in events),
        "budget": latr.budget_text(),
        "teachings": [
            {
                "episode": ev.episode,
                "outcome": ev.outcome,
                "transitions": ev.transitions,
                "demo_return": _num(ev.demo_return),
                "seconds": _num(ev.seconds),
                "source": ev.source,
            }
            for ev in events
        ],
        "schedule": {
            "n_demo_ini": _num(latr.schedule.n_demo_ini),
            "decay_ratio": _num(latr.schedule.decay_ratio),
        },
    }


# ---- the web app -------------------------------------------------------------------------
class ConsoleApp:
    """The Starlette app of the console and the uvicorn server that runs it in a thread.

    Args:
        session: the state machine the commands go to.
        dashboard: returns the training's dashboard (:func:`training_view`), or None.
        config: host, port and refresh period.
    """

    def __init__(
        self,
        session: TeachingSession,
        dashboard: Callable[[], dict[str, Any] | None],
        config: WebConfig,
    ) -> None:
        import uvicorn
        from starlette.applications import Starlette
        from starlette.routing import Route, WebSocketRoute

        self.session = session
        self.dashboard = dashboard
        self.config = config
        self._training_json = json.dumps({"type": "training", "latr": False})
        self._training_version = 0
        self._training_at = -math.inf
        self._lock = threading.Lock()
        self.app = Starlette(
            routes=[
                Route("/", self._page),
                Route("/state", self._state),
                WebSocketRoute("/ws", self._socket),
            ]
        )
        family = socket.AF_INET6 if ":" in config.host else socket.AF_INET
        self.sock = socket.socket(family, socket.SOCK_STREAM)
        self.sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            self.sock.bind((config.host, config.port))
        except OSError as err:
            self.sock.close()
            raise TeachingError(
                f"the browser console cannot listen on {config.host}:{config.port} ({err}); "
                "choose another port (--web-port, 0 for any free one)"
            ) from err
        self.port = int(self.sock.getsockname()[1])
        self.server = uvicorn.Server(
            uvicorn.Config(
                self.app,
                log_level="warning",
                lifespan="off",
                timeout_graceful_shutdown=1,
            )
        )
        self.thread = threading.Thread(
            target=self.server.run, kwargs={"sockets": [self.sock]}, daemon=True, name="latr-web"
        )

    def start(self, timeout: float = 10.0) -> None:
        """Start serving; returns once the server accepts connections."""
        self.thread.start()
        t_end = time.monotonic() + timeout
        while not self.server.started:
            if not self.thread.is_alive() or time.monotonic() > t_end:
                raise TeachingError(
                    f"the browser console's server did not start on port {self.port}"
                )
            time.sleep(0.01)

    def close(self) -> None:
        """Stop serving (open pages see the connection close)."""
        self.server.should_exit = True
        if self.thread.is_alive():
            self.thread.join(timeout=5.0)
        self.sock.close()

    # ---- content --------------------------------------------------------------------------
    def training_json(self) -> tuple[int, str]:
        """The dashboard's JSON, recomputed at most every ``refresh_seconds``."""
        with self._lock:
            now = time.monotonic()
            if now - self._training_at >= self.config.refresh_seconds:
                self._training_at = now
                try:
                    view = self.dashboard()
                except Exception as err:  # a dashboard read must never stop the console
                    logger.debug("dashboard not readable this time: %s", err)
                    view = None
                if view is not None:
                    text = json.dumps(view)
                    if text != self._training_json:
                        self._training_json = text
                        self._training_version += 1
            return self._training_version, self._training_json

    async def _page(self, request: Any) -> Any:
        from starlette.responses import HTMLResponse

        from latr.teachers.web_page import PAGE

        return HTMLResponse(PAGE)

    async def _state(self, request: Any) -> Any:
        from starlette.responses import JSONResponse

        return JSONResponse(
            {
                "session": self.session.view(),
                "training": json.loads(self.training_json()[1]),
            }
        )

    async def _socket(self, ws: Any) -> None:
        from starlette.websockets import WebSocketDisconnect

        await ws.accept()
        self.session.connect()
        replies: asyncio.Queue[dict[str, Any]] = asyncio.Queue()
        sender = asyncio.create_task(self._send_loop(ws, replies))
        try:
            while True:
                msg = await ws.receive()
                if msg["type"] == "websocket.disconnect":
                    break
                raw = msg.get("text")
                if raw is None:
                    raw = msg.get("bytes") or b""
                try:
                    command = json.loads(raw)
                    kind = command.get("type") if isinstance(command, dict) else None
                except (ValueError, UnicodeDecodeError):
                    kind = None
                reply = self.session.handle(raw)
                await replies.put(reply.to_json(kind if isinstance(kind, str) else None))
        except WebSocketDisconnect:
            pass
        finally:
            sender.cancel()
            with contextlib.suppress(asyncio.CancelledError, Exception):
                await sender
            self.session.disconnect()

    async def _send_loop(self, ws: Any, replies: asyncio.Queue[dict[str, Any]]) -> None:
        s = self.session
        seen_session = seen_image = seen_training = -1
        while True:
            while not replies.empty():
                await ws.send_text(json.dumps(replies.get_nowait()))
            if s.version != seen_session:
                seen_session = s.version
                await ws.send_text(json.dumps(s.view()))
            if s.image_version != seen_image and s.image is not None:
                seen_image = s.image_version
                await ws.send_text(json.dumps({"type": "frame", "image": s.image}))
            version, text = self.training_json()
            if version != seen_training:
                seen_training = version
                await ws.send_text(text)
            try:
                reply = await asyncio.wait_for(replies.get(), timeout=0.02)
            except TimeoutError:
                continue
            await ws.send_text(json.dumps(reply))


# ---- the teacher -------------------------------------------------------------------------
class _Abandoned(Exception):
    """No browser came back in time during a teaching."""


class _Taught(NamedTuple):
    """What one teaching recorded before the person's judgement."""

    states: np.ndarray
    rewards: np.ndarray
    terminated: np.ndarray
    truncated: np.ndarray
    hidden_actions: np.ndarray
    keys: list[int]
    summary: str


class WebTeacher:
    """Teachings by a person in the browser console (module docstring).

    Two ways to teach, chosen by the environment:

    - **keys choose the actions** (a discrete action space of at most ten actions, e.g. the
      pendulum: the arrows push the cart left and right): the chosen action of each frame is
      logged as the hidden action;
    - **keys nudge the push on the forearms** (the humanoid's tools, any environment with
      ``run_teaching``, e.g. ``latr/Hacksaw-v0``): the controller runs on F_def and each hand's
      push on its forearm changes by ``push_step`` per key press, through the kinesthetic path
      of :mod:`latr.teachers.kinesthetic` (the wrist sensors measure the resultant); the hidden
      actions are the learner's actions that follow the realised wrist press
      (:func:`latr.teachers.kinesthetic.hidden_actions`), the keys go to the teacher's log.

    Starts serving at construction, so that the page shows the training before the first
    request; :meth:`close` stops the server.

    Args:
        env_id: the learner's environment id (the teacher makes its own environment).
        config: serving and pacing (default :class:`WebConfig`).
        speaker: says the request aloud (None: shown only).
        env_kwargs: keyword arguments of ``gym.make`` (the learner's, e.g. a tool's config).

    Raises:
        TeachingError: an action space the keys cannot drive, or a port that cannot be used.
    """

    def __init__(
        self,
        env_id: str,
        config: WebConfig | None = None,
        speaker: Speaker | None = None,
        env_kwargs: dict[str, Any] | None = None,
    ) -> None:
        import latr.envs  # noqa: F401  (registers the project's ids)
        from latr.robot.render import ensure_gl

        ensure_gl()  # before MuJoCo is loaded: its offscreen rendering needs a GL backend
        self.config = config if config is not None else WebConfig()
        self.env = gym.make(env_id, **(env_kwargs or {}))
        space = self.env.action_space
        self.tool = callable(getattr(self.env.unwrapped, "run_teaching", None))
        if self.tool:
            controls = nudge_controls(self.config.push_step)
        elif isinstance(space, gym.spaces.Discrete) and int(space.n) <= MAX_ACTIONS:
            controls = key_controls(int(space.n))
        else:
            raise TeachingError(
                f"the browser console drives discrete actions with at most {MAX_ACTIONS} "
                f"choices by keys, or a tool's push on the forearms; {env_id} has {space}"
            )
        self.env_id = env_id
        self.observation_space: gym.Space[Any] = self.env.observation_space
        self.action_space: gym.Space[Any] = space
        self.speaker = speaker
        self.session = TeachingSession(controls, self.config)
        if self.tool:
            self.session.key_hint = (
                "each press changes that hand's push on its forearm, which holds until the next"
            )
        self.log: list[dict[str, Any]] = []
        self._model: Any = None
        self._renderer: Any = None
        self._render_failed = False
        self._render_next = -math.inf  # the wall time of the next rendering of a tool's scene
        if self.config.host not in LOCAL_HOSTS:
            logger.warning(
                "the teaching console listens on %s: anyone who can reach port %d there can "
                "teach this robot",
                self.config.host,
                self.config.port,
            )
        self.app = ConsoleApp(self.session, self._dashboard, self.config)
        self.app.start()
        logger.info("teaching console at %s", self.url)

    @property
    def url(self) -> str:
        """The console's address."""
        host = self.config.host
        shown = f"[{host}]" if ":" in host else host
        return f"http://{shown}:{self.app.port}/"

    def watch(self, model: Any) -> None:
        """Show ``model``'s training (a LATR model) on the dashboard."""
        self._model = model

    def _dashboard(self) -> dict[str, Any] | None:
        return None if self._model is None else training_view(self._model)

    def close(self) -> None:
        """Stop the server and close the environment."""
        self.app.close()
        self.env.close()

    # ---- the teaching -------------------------------------------------------------------
    def demonstrate(self, rng: np.random.Generator) -> Demonstration | None:
        """One teaching in the browser; None if declined, rejected or abandoned."""
        s, c = self.session, self.config
        latr = getattr(self._model, "latr", None)
        started = time.monotonic()
        if self.speaker is not None:
            self.speaker.say()
        logger.warning("robot: %s (teach at %s)", c.request, self.url)
        s.open_request(None if latr is None else int(latr.episode))
        answer = s.wait(lambda: s.phase == "teaching" or s.decision is not None)
        if answer == "abandoned":
            self._close(started, "abandoned")
            return None
        if s.decision == "reject":
            self._close(started, "declined")
            return None
        seed = int(rng.integers(2**31 - 1))
        try:
            taught = self._teach_tool(seed) if self.tool else self._teach_actions(seed)
        except _Abandoned:
            self._close(started, "abandoned")
            return None
        if taught is None:
            self._close(started, "empty")
            return None
        frames = len(taught.rewards)
        s.set_phase(
            "judging",
            f"the teaching took {frames} frames, {taught.summary}: was it successful? "
            "Accept or Reject",
        )
        answer = s.wait(lambda: s.decision is not None)
        if answer == "abandoned":
            self._close(started, "abandoned", taught)
            return None
        if s.decision != "accept":
            self._close(started, "rejected", taught)
            return None
        demo = Demonstration(  # assembled whole, only now: never a half-stored teaching
            obs=taught.states[:-1].copy(),
            next_obs=taught.states[1:].copy(),
            rewards=taught.rewards.astype(np.float32),
            terminated=taught.terminated.copy(),
            truncated=taught.truncated.copy(),
            hidden_actions=taught.hidden_actions,
            source="web",
            info={"seed": float(seed)},
        )
        self._close(started, "stored", taught)
        return demo

    def _pace(self, deadline: float) -> bool:
        """Wait for the frame's wall time; False if the person pressed Stop.

        With no browser connected the teaching pauses (and the next frame's time starts when
        one is back).

        Raises:
            _Abandoned: no browser for ``abandon_seconds``.
        """
        s = self.session
        if s.wait(lambda: s.stop_requested, deadline) == "abandoned":
            raise _Abandoned
        if s.clients == 0 and not s.stop_requested:  # nobody watches: the teaching pauses
            if s.wait(lambda: s.clients > 0 or s.stop_requested) == "abandoned":
                raise _Abandoned
        return not s.stop_requested

    def _teach_actions(self, seed: int) -> _Taught | None:
        """The keys choose the actions, one frame per ``frame_seconds``."""
        s, c = self.session, self.config
        obs, _ = self.env.reset(seed=seed)
        states, rewards, terms, truncs, actions = [obs], [], [], [], []
        s.progress(0, 0.0, scene_image(self.env, obs))
        deadline = time.monotonic()
        for k in range(c.max_frames):
            deadline = max(deadline + c.frame_seconds, time.monotonic())
            if not self._pace(deadline):
                break
            s.take_presses()  # the newest choice holds (s.action): no key, the last action
            action = s.action
            obs, reward, term, trunc, _ = self.env.step(action)
            states.append(obs)
            rewards.append(float(reward))
            terms.append(bool(term))
            truncs.append(bool(trunc) or k == c.max_frames - 1)
            actions.append(action)
            s.progress(k + 1, sum(rewards), scene_image(self.env, obs), f"action {action}")
            if term or truncs[-1]:
                break
        if not actions:
            return None
        truncs[-1] = truncs[-1] or not terms[-1]  # stopped early: the episode was cut here
        return _Taught(
            states=np.asarray(states),
            rewards=np.asarray(rewards, dtype=float),
            terminated=np.asarray(terms, dtype=bool),
            truncated=np.asarray(truncs, dtype=bool),
            hidden_actions=np.asarray(actions, dtype=np.int64),
            keys=actions,
            summary=f"reward {sum(rewards):g}",
        )

    def _teach_tool(self, seed: int) -> _Taught | None:
        """The keys nudge each hand's push on its forearm; the controller runs on F_def."""
        from latr.teachers.kinesthetic import PRESS_FEATURES, hidden_actions

        s, c = self.session, self.config
        env: Any = self.env.unwrapped  # a tool env (ToolEnv): run_teaching, config, sim
        lo, hi = c.push_limits
        push = np.zeros(2)  # down on the (right, left) forearm [N]
        keys: list[int] = []
        stopped = False
        pushed = 0  # frames the person taught before letting go
        deadline = time.monotonic()

        def person(k: int, state: np.ndarray) -> np.ndarray:
            nonlocal deadline, stopped, pushed
            if not stopped:
                deadline = max(deadline + c.frame_seconds, time.monotonic())
                stopped = not self._pace(deadline)
            if stopped:  # Stop: the person lets go, the stroke plays out
                push[:] = 0.0
            else:
                pushed += 1
                for i in s.take_presses():
                    hand, sign = NUDGES[i]
                    push[hand] = np.clip(push[hand] + sign * c.push_step, lo, hi)
                    keys.append(i)
                p = np.asarray(state, dtype=float)[list(PRESS_FEATURES)]
                detail = (
                    f"push on the forearms: right {push[0]:g} N, left {push[1]:g} N; wrist "
                    f"press: right {p[0]:.1f} N, left {p[1]:.1f} N"
                )
                image = self._render_tool()
                if image is None and self._render_failed:  # no GL: the forces as bars
                    image = png_data_url(draw_pushes(push, p, c.push_limits, c.image_size))
                s.progress(k, 0.0, image, detail)
            out = np.zeros((2, 3))
            out[:, 2] = -push  # down (world -z) on the (right, left) forearm
            return out

        try:
            run = env.run_teaching(person, seed=seed)
        finally:  # the renderer belongs to this thread's GL context
            if self._renderer is not None:
                self._renderer.close()
                self._renderer = None
        if len(run.rewards) == 0 or pushed == 0:
            return None
        press = run.states[:, list(PRESS_FEATURES)].astype(float)
        cfg = env.config
        return _Taught(
            states=np.asarray(run.states),
            rewards=np.asarray(run.rewards, dtype=float),
            terminated=np.asarray(run.terminated, dtype=bool),
            truncated=np.asarray(run.truncated, dtype=bool),
            hidden_actions=hidden_actions(press, cfg.action_steps, cfg.target_limits),
            keys=keys,
            summary=teaching_summary(run),
        )

    def _render_tool(self) -> str | None:
        """The humanoid at the workbench now (MuJoCo offscreen), or None where it cannot.

        Renders at most a quarter of the wall time: where one image takes longer than a few
        frames (software rendering), frames in between show the last image.
        """
        now = time.monotonic()
        if self._render_failed or now < self._render_next:
            return None
        sim = cast(Any, self.env.unwrapped).sim
        try:
            import mujoco

            from latr.robot.render import VIEWS

            if self._renderer is None:
                w, h = self.config.image_size
                self._renderer = mujoco.Renderer(sim.model, h, w)
            cam = mujoco.MjvCamera()
            cam.lookat[:] = (0.35, 0.0, 0.8)  # the hands and the tool
            azimuth, elevation, _ = VIEWS["front"]
            cam.azimuth, cam.elevation, cam.distance = azimuth, elevation, 1.5
            self._renderer.update_scene(sim.data, camera=cam)
            image = png_data_url(self._renderer.render(), jpeg=True)
            self._render_next = now + 3.0 * (time.monotonic() - now)
            return image
        except Exception as err:  # no GL backend: teach without the picture
            self._render_failed = True
            logger.warning("the scene cannot be rendered (%s); set MUJOCO_GL=egl or osmesa", err)
            return None

    def _close(self, started: float, outcome: str, taught: _Taught | None = None) -> None:
        """End the request: log it and go back to ``training``; nothing is returned (stored)."""
        seconds = time.monotonic() - started
        keys = [] if taught is None else taught.keys
        counts = np.bincount(np.asarray(keys, dtype=np.int64), minlength=self.session.n_actions)
        self.log.append(
            {
                "outcome": outcome,
                "frames": 0 if taught is None else len(taught.rewards),
                "seconds": round(seconds, 3),
                "return": None if taught is None else float(np.sum(taught.rewards)),
                "keys": [int(x) for x in counts],
            }
        )
        text = {
            "stored": "stored: the learner gets the states, not your keys",
            "rejected": "rejected: nothing is stored",
            "declined": "declined: nothing is stored",
            "abandoned": "no browser answered in time: a rejected teaching, nothing is stored",
            "empty": "stopped before the first frame: nothing is stored",
        }[outcome]
        logger.warning("teaching %s", text)
        self.session.set_phase("training", f"{text}; training goes on")

    def describe(self) -> dict[str, Any]:
        """The pacing, the address, the keys and the log of the teachings."""
        return {
            "mode": "tool push" if self.tool else "actions",
            "frame_seconds": self.config.frame_seconds,
            "host": self.config.host,
            "port": self.app.port,
            "abandon_seconds": self.config.abandon_seconds,
            "keys": {c.key: c.label for c in self.session.controls},
            "teachings": list(self.log),
        }


__all__ = [
    "COMMANDS",
    "NUDGES",
    "OUTCOMES",
    "PHASES",
    "ConsoleApp",
    "Control",
    "Reply",
    "TeachingSession",
    "WebConfig",
    "WebTeacher",
    "draw_cartpole",
    "draw_pushes",
    "key_controls",
    "nudge_controls",
    "png_data_url",
    "scene_image",
    "training_view",
]
