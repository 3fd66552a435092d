"""A screenshot of the browser teaching console during a request (``docs/web_console.png``).

Trains the pendulum with LATR and the browser console (``latr.teachers.web``) in this process,
while a headless Chromium (Playwright driving the system's browser, e.g. Debian's
``/usr/bin/chromium``; no browser download) plays the person: it teaches the first request with
the arrow keys and accepts, then photographs the console while it teaches the second one.

    .venv/bin/python scripts/web_console_screenshot.py [--out docs/web_console.png]
        [--chromium /usr/bin/chromium] [--episodes 30] [--env latr/Hacksaw-v0]

With ``--env latr/Hacksaw-v0`` it teaches the hacksaw instead (both hands press harder; the
scene is MuJoCo's offscreen rendering, ``MUJOCO_GL=egl``).
"""

from __future__ import annotations

import argparse
import math
import shutil
import sys
import tempfile
import threading
import time
from pathlib import Path
from typing import Any

ENV_ID = "latr/SparseCartPole-v0"


def find_chromium(given: str | None) -> str:
    """The browser to drive: ``given``, or Chromium on the PATH."""
    for name in (given, "chromium", "chromium-browser"):
        path = shutil.which(name) if name else None
        if path:
            return path
    sys.exit("no Chromium found: apt-get install chromium (or give --chromium PATH)")


def teach(page: Any, teacher: Any, seconds: float, shot: Path | None = None) -> None:
    """Answer a request: Start, balance with the arrows, (photograph,) Stop and Accept.

    The person watches the pole (here: the teacher's environment's state, what the picture
    shows) and presses the arrow that moves the cart under it.
    """
    page.wait_for_selector('body[data-phase="requested"]', timeout=300_000)
    if shot is not None:
        page.wait_for_timeout(600)  # the request's banner, as the person first sees it
    page.click("#start")
    page.wait_for_selector('body[data-phase="teaching"]')
    t_end = time.monotonic() + seconds
    pressed = None
    while time.monotonic() < t_end and page.get_attribute("body", "data-phase") == "teaching":
        x, v, theta, omega = teacher.env.unwrapped.state
        key = "ArrowRight" if theta + 0.5 * omega + 0.05 * v + 0.01 * x > 0 else "ArrowLeft"
        if key != pressed:
            page.keyboard.press(key)
            pressed = key
        page.wait_for_timeout(10)
    if shot is not None and page.get_attribute("body", "data-phase") == "teaching":
        page.screenshot(path=str(shot), full_page=True)
    if page.get_attribute("body", "data-phase") == "teaching":
        page.click("#stop")
    page.wait_for_selector('body[data-phase="judging"]', timeout=60_000)
    page.click("#accept")
    page.wait_for_selector('body[data-phase="training"]')


def teach_tool(page: Any, shot: Path) -> None:
    """Answer a tool's request: Start, press both hands 25 N harder, photograph, Accept."""
    page.wait_for_selector('body[data-phase="requested"]', timeout=600_000)
    page.click("#start")
    page.wait_for_selector('body[data-phase="teaching"]')
    for key in ("ArrowUp", "w") * 5:
        page.keyboard.press(key)
    page.wait_for_timeout(4000)
    page.wait_for_function("document.getElementById('scene').src.startsWith('data:image')")
    page.screenshot(path=str(shot), full_page=True)
    page.wait_for_selector('body[data-phase="judging"]', timeout=600_000)
    page.click("#accept")
    page.wait_for_selector('body[data-phase="training"]')


def main() -> None:
    """Train, teach twice, and write the screenshot taken during the second request."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=Path("docs/web_console.png"))
    ap.add_argument("--chromium", default=None, help="the browser's executable")
    ap.add_argument("--episodes", type=int, default=30)
    ap.add_argument(
        "--env", default=ENV_ID, help="the pendulum, or a tool (latr/Hacksaw-v0: 5 episodes)"
    )
    args = ap.parse_args()
    chromium = find_chromium(args.chromium)

    import torch
    from playwright.sync_api import sync_playwright

    from latr.experiments.runner import TrainSpec, run_training
    from latr.learners.sb3 import LATRConfig
    from latr.teachers.web import WebConfig, WebTeacher

    torch.set_num_threads(1)
    tool = args.env != ENV_ID
    teacher = WebTeacher(args.env, WebConfig(frame_seconds=0.05, port=0))
    if tool:  # one request, before episode 4
        latr = LATRConfig(window=1, improve_threshold=math.inf, interval=4, seed=0, max_requests=1)
    else:
        latr = LATRConfig(window=2, improve_threshold=math.inf, interval=10, seed=0, max_requests=2)
    episodes = 5 if tool else args.episodes
    spec = TrainSpec(
        args.env, latr=latr, seed=0, episodes=episodes, tensorboard=False, save_agent=False
    )
    errors: list[BaseException] = []

    def train(out: Path) -> None:
        try:
            run_training(spec, out, teacher)
        except BaseException as err:  # shown after the browser is closed
            errors.append(err)

    with tempfile.TemporaryDirectory() as tmp:
        worker = threading.Thread(target=train, args=(Path(tmp) / "run",), daemon=True)
        worker.start()
        args.out.parent.mkdir(parents=True, exist_ok=True)
        with sync_playwright() as p:
            browser = p.chromium.launch(
                executable_path=chromium, headless=True, args=["--no-sandbox"]
            )
            page = browser.new_page(viewport={"width": 1280, "height": 820})
            page.goto(teacher.url)
            if tool:
                teach_tool(page, args.out)
            else:
                teach(page, teacher, seconds=1.5)
                teach(page, teacher, seconds=2.5, shot=args.out)
            browser.close()
        worker.join(timeout=600)
    teacher.close()
    if errors:
        raise errors[0]
    if not args.out.is_file():
        sys.exit("the pole fell before the screenshot; run it again")
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
