"""`mlmove bench page`: how soon a person who opens the sandbox sees the map, in headless
Chromium against the real service on loopback (software WebGL: a pessimistic machine).

map_seconds: from navigating to the page until the view area shows the map (the page's 2-D
    radar, drawn while the 3-D viewer loads): many colours, where a blank or loading view has few.
players_seconds: until the players are on it too (pixels of the CT colour).
view_3d_seconds: until the 3-D viewer has taken over (the 2-D map hidden) and its picture has
    settled (software WebGL draws the first frames dim).
"""

from __future__ import annotations

import contextlib
import time
from pathlib import Path

import numpy as np

from .browser import Browser
from .serve import post_json, running_service

POLL_S = 0.25
SESSION = {"default_source": "idle", "auto_restart": False, "paused": True}


def bench_page(timeout: float = 120.0) -> dict:
    with running_service() as (_app, base), contextlib.closing(Browser()) as browser:
        sid = post_json(base, "/api/sessions", SESSION)["id"]
        return watch_start_up(browser, f"{base}/#session={sid}", timeout)


def watch_start_up(browser: Browser, url: str, timeout: float = 120.0) -> dict:
    """Open url and time what the view area shows (see the module's figures)."""
    browser.send("Page.navigate", url=url)
    began = time.time()
    while not browser.js("document.getElementById('viewer') !== null"):
        time.sleep(0.05)  # the new page's elements exist
    return until_drawn(browser, timeout, began)


def until_drawn(browser: Browser, timeout: float = 120.0, began: float | None = None) -> dict:
    """Seconds from `began` (default: now) until the view area showed the map, the players
    and the 3-D view."""
    began, seen, brightness = began or time.time(), {}, None
    while time.time() - began < timeout:
        now, pixels = time.time() - began, view_pixels(browser)
        if len(np.unique(pixels.reshape(-1, 3), axis=0)) > 200:
            seen.setdefault("map_seconds", now)
        if bluish(pixels).sum() > 20:
            seen.setdefault("players_seconds", now)
        if browser.js("document.getElementById('loading').hidden"):
            mean = pixels.mean()  # a dim start-up is below 30; the drawn map stays put
            if 30 < mean < 150 and brightness is not None and abs(mean - brightness) < 2:
                return {**seen, "view_3d_seconds": now}
            brightness = mean
        time.sleep(POLL_S)
    raise TimeoutError(f"the 3-D view was not drawn within {timeout} s (so far: {seen})")


def view_pixels(browser: Browser, save: Path | None = None) -> np.ndarray:
    """The view area's part of the page (the viewer and what the page draws over it); the
    whole screenshot is also written to `save` if given."""
    left, top = browser.js(
        "(() => { const r = document.getElementById('viewer').getBoundingClientRect();"
        " return [r.left, r.top]; })()"
    )
    return browser.pixels(save)[int(top) :, int(left) :]


def bluish(pixels: np.ndarray) -> np.ndarray:
    """Where the pixels are CT blue (lit figures are lighter than the team colour)."""
    r, g, b = pixels[..., 0], pixels[..., 1], pixels[..., 2]
    return (b > 150) & (b > r + 60) & (b > g + 25)
