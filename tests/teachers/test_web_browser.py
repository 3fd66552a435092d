"""The browser console end to end: Chromium (Debian's, headless) teaches a real training run.

`latr train --teacher web` trains the pendulum in a child process; Playwright drives the system
Chromium (``/usr/bin/chromium``, installed by ``make system``; no browser download) as a person
who waits for the request, starts, teaches with the arrow keys and accepts.
"""

import csv
import json
import os
import shutil
import socket
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

import pytest

LATR = str(Path(sys.executable).with_name("latr"))


def _chromium() -> str:
    for name in (os.environ.get("LATR_CHROMIUM", ""), "chromium", "chromium-browser"):
        path = shutil.which(name) if name else None
        if path:
            return path
    pytest.skip(
        "no Chromium to drive: install Debian's (`make system` as root, or "
        "`apt-get install chromium`), or point LATR_CHROMIUM at one"
    )


@pytest.fixture(scope="module")
def browser():
    sync_api = pytest.importorskip(
        "playwright.sync_api", reason="Playwright drives the browser (pip install -e .[dev])"
    )
    executable = _chromium()
    with sync_api.sync_playwright() as p:
        try:
            b = p.chromium.launch(executable_path=executable, headless=True, args=["--no-sandbox"])
        except sync_api.Error as err:
            pytest.skip(f"Chromium at {executable} does not start headless: {err}")
        yield b
        b.close()


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def _wait_for_server(url: str, child: subprocess.Popen, timeout: float = 60.0) -> None:
    t_end = time.monotonic() + timeout
    while time.monotonic() < t_end:
        if child.poll() is not None:
            raise AssertionError(f"latr train ended early: {child.communicate()}")
        try:
            with urllib.request.urlopen(url + "state", timeout=1):
                return
        except OSError:
            time.sleep(0.1)
    raise AssertionError(f"no console at {url}")


def test_a_person_in_the_browser_answers_a_request_teaches_with_keys_and_accepts(tmp_path, browser):
    out, port = tmp_path / "run", _free_port()
    args = ["train", "--out", str(out), "--episodes", "6", "--k", "1", "--m", "2", "--ir", "inf"]
    args += ["--teacher", "web:0.05", "--web-port", str(port), "--web-timeout", "30"]
    env = {**os.environ, "OMP_NUM_THREADS": "1"}
    child = subprocess.Popen([LATR, *args], stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=env)
    url = f"http://127.0.0.1:{port}/"
    try:
        _wait_for_server(url, child)
        page = browser.new_page()
        page.goto(url)
        # the request, prominent, at episode 4 (k = 1: three rewards; m = 2)
        page.wait_for_selector('body[data-phase="requested"]', timeout=60_000)
        assert page.is_visible("#request") and "Help!" in page.inner_text("#request")
        assert page.is_disabled("#accept")  # no teaching to accept yet
        page.wait_for_function(  # the dashboard, refreshed every 0.5 s
            "document.getElementById('stats').innerText.includes('R_{k;0}')", timeout=10_000
        )
        page.click("#start")
        page.wait_for_selector('body[data-phase="teaching"]')
        page.wait_for_function("document.getElementById('scene').src.startsWith('data:image')")
        page.keyboard.press("ArrowRight")  # push right until the pole falls
        page.wait_for_selector('body[data-phase="judging"]', timeout=30_000)
        assert page.is_enabled("#accept") and page.is_disabled("#start")
        page.click("#accept")
        page.wait_for_selector('body[data-phase="training"]')
        assert "stored" in page.inner_text("#message")
        page.wait_for_function(
            "document.querySelectorAll('#history tbody tr').length === 1", timeout=10_000
        )
        assert "stored" in page.inner_text("#history")
        # the next request (episode 6) the person declines: a failed teaching
        page.wait_for_selector('body[data-phase="requested"]', timeout=60_000)
        page.click("#reject")
        page.wait_for_selector('body[data-phase="training"]')
        assert "declined" in page.inner_text("#message")
        _, stderr = child.communicate(timeout=60)
    finally:
        if child.poll() is None:
            child.kill()
            child.wait()
    assert child.returncode == 0, stderr.decode()
    with open(out / "teachings.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    assert [(r["episode"], r["outcome"]) for r in rows] == [("4", "stored"), ("6", "failed")]
    assert rows[0]["source"] == "web"
    teacher = json.loads((out / "summary.json").read_text())["teacher"]
    assert teacher["class"] == "WebTeacher"
    log = teacher["details"]["teachings"]
    assert [t["outcome"] for t in log] == ["stored", "declined"]
    # the keys went to the log (action 0 until the arrow came, then 1), not to the learner
    left, right = log[0]["keys"]
    assert right > 0 and left + right == int(rows[0]["transitions"])
    with open(out / "episodes.csv", newline="") as f:
        episodes = list(csv.DictReader(f))
    assert episodes[3]["taught"] == "1" and episodes[3]["demo_accuracy"] != ""
