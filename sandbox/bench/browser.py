"""A small headless-Chromium driver over the DevTools protocol (no Playwright needed): open a
page, run JavaScript, send real mouse and key events, take screenshots."""

from __future__ import annotations

import atexit
import base64
import contextlib
import io
import itertools
import json
import os
import shutil
import signal
import socket
import subprocess
import tempfile
import time
import urllib.request
from pathlib import Path

import numpy as np
from PIL import Image
from websockets.sync.client import connect

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
FLAGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--enable-unsafe-swiftshader",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--no-first-run",
    "--window-size=1200,800",
    "--disable-background-timer-throttling",  # the page streams held keys at 60 Hz
    "--disable-renderer-backgrounding",
    "--disable-backgrounding-occluded-windows",
]


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class Browser:
    def __init__(self):
        if CHROMIUM is None:
            raise RuntimeError("chromium is not installed (apt-get install -y chromium)")
        self.profile = tempfile.mkdtemp(prefix="chromium-")
        port = free_port()
        self.process = subprocess.Popen(
            [
                CHROMIUM,
                *FLAGS,
                f"--user-data-dir={self.profile}",
                f"--remote-debugging-port={port}",
            ],
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
            start_new_session=True,  # its own process group, closed whole (see close)
        )
        atexit.register(self.close)
        self.endpoint = f"http://127.0.0.1:{port}"
        deadline = time.time() + 30
        while True:
            try:
                urllib.request.urlopen(f"{self.endpoint}/json/version", timeout=1)
                break
            except OSError:
                if time.time() > deadline:
                    raise
                time.sleep(0.2)
        targets = json.loads(
            urllib.request.urlopen(f"{self.endpoint}/json/list", timeout=10).read()
        )
        target = next(t for t in targets if t["type"] == "page")  # the foreground tab
        self.ws = connect(target["webSocketDebuggerUrl"], max_size=None, open_timeout=10)
        self._ids = itertools.count(1)
        self.send("Page.enable")
        self.send("Runtime.enable")
        self.send("Page.bringToFront")  # a focused, visible page: timers run at full rate
        self.send("Emulation.setFocusEmulationEnabled", enabled=True)

    def send(self, method: str, **params) -> dict:
        msg_id = next(self._ids)
        self.ws.send(json.dumps({"id": msg_id, "method": method, "params": params}))
        while True:
            reply = json.loads(self.ws.recv(timeout=60))
            if reply.get("id") == msg_id:
                if "error" in reply:
                    raise RuntimeError(f"{method}: {reply['error']}")
                return reply.get("result", {})

    def goto(self, url: str, settle: float = 8.0) -> None:
        self.send("Page.navigate", url=url)
        time.sleep(settle)  # the viser client unpacks and connects

    def js(self, expression: str):
        result = self.send(
            "Runtime.evaluate", expression=expression, awaitPromise=True, returnByValue=True
        )
        if "exceptionDetails" in result:
            raise RuntimeError(f"{expression}: {result['exceptionDetails']}")
        return result["result"].get("value")

    def screenshot(self, path: Path) -> Path:
        Path(path).write_bytes(self._png())
        return Path(path)

    def pixels(self, save: Path | None = None) -> np.ndarray:
        """The page as it is on screen now, (h, w, 3) ints; also written to `save` if given."""
        png = self._png()
        if save is not None:
            Path(save).write_bytes(png)
        return np.asarray(Image.open(io.BytesIO(png)).convert("RGB")).astype(int)

    def _png(self) -> bytes:
        return base64.b64decode(self.send("Page.captureScreenshot", format="png")["data"])

    def mouse(self, kind: str, x: float, y: float, button: str = "left", buttons: int = 1) -> None:
        self.send(
            "Input.dispatchMouseEvent",
            type=kind,
            x=x,
            y=y,
            button=button,
            buttons=buttons,
            clickCount=1,
        )

    def drag(self, start: tuple[float, float], end: tuple[float, float], steps: int = 12) -> None:
        self.mouse("mouseMoved", *start, button="none", buttons=0)
        self.mouse("mousePressed", *start)
        for k in range(1, steps + 1):
            f = k / steps
            self.mouse(
                "mouseMoved", start[0] + (end[0] - start[0]) * f, start[1] + (end[1] - start[1]) * f
            )
            time.sleep(0.06)
        self.mouse("mouseReleased", *end)

    def key(self, kind: str, code: str, key: str) -> None:
        self.send("Input.dispatchKeyEvent", type=kind, code=code, key=key)

    def close(self) -> None:
        """Ends Chromium with all its helper processes: a GPU process left behind keeps
        rendering the last page in software, a core's worth of CPU, for as long as it lives.
        Also run at exit, so an interrupted test run leaves none behind."""
        if self.process.poll() is not None:
            return
        with contextlib.suppress(Exception):
            self.ws.close()
        with contextlib.suppress(ProcessLookupError):
            os.killpg(self.process.pid, signal.SIGTERM)
        try:
            self.process.wait(timeout=10)
        except subprocess.TimeoutExpired:
            os.killpg(self.process.pid, signal.SIGKILL)
            self.process.wait(timeout=10)
        shutil.rmtree(self.profile, ignore_errors=True)


def text(browser, selector: str) -> str:
    return browser.js(f"document.querySelector({json.dumps(selector)}).textContent")


def click(browser, selector: str) -> None:
    browser.js(f"document.querySelector({json.dumps(selector)}).click()")


def set_input(browser, selector: str, value) -> None:
    """Set a form field and fire its change event, as a person's edit would."""
    browser.js(
        f"(() => {{ const e = document.querySelector({json.dumps(selector)});"
        f" e.value = {json.dumps(str(value))}; e.dispatchEvent(new Event('change')); }})()"
    )
