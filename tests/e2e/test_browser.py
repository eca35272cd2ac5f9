"""The sandbox in a real headless Chromium against the real service on loopback: the page shows
the map and players, a player dragged in the viewer lands where it was dropped, keys move a
player under human control, and a recorded clip plays from its standalone HTML page.

Screenshots go to build/screenshots/ (look at them)."""

import json
import time
import urllib.request
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from sandbox.bench.serve import running_service
from sandbox.view.scene import CAMERA_FOV, CAMERA_HEIGHT, SCALE
from tests.e2e.browser import CHROMIUM, Browser
from tests.simulator.helpers import open_ground

SHOTS = Path(__file__).resolve().parents[2] / "build" / "screenshots"

pytestmark = [
    pytest.mark.browser,
    pytest.mark.skipif(CHROMIUM is None, reason="chromium is not installed"),
]


@pytest.fixture(scope="module")
def service():
    with running_service() as (_app, base):  # uvicorn as `mlmove serve` runs it
        yield base


@pytest.fixture(scope="module")
def browser():
    b = Browser()
    yield b
    b.close()


def call(base, method, path, body=None):
    data = None if body is None else json.dumps(body).encode()
    req = urllib.request.Request(
        base + path, data=data, method=method, headers={"Content-Type": "application/json"}
    )
    with urllib.request.urlopen(req, timeout=30) as r:
        return json.loads(r.read() or "null")


def wait_for(condition, timeout: float = 10.0) -> None:
    deadline = time.time() + timeout
    while not condition():
        assert time.time() < deadline, "timed out"
        time.sleep(0.1)


def viewer_pixels(browser, path) -> np.ndarray:
    """The viewer's part of a screenshot, as (h, w, 3) ints."""
    left, top = browser.js(
        "(() => { const r = document.getElementById('viewer').getBoundingClientRect();"
        " return [r.left, r.top]; })()"
    )
    shot = np.asarray(Image.open(browser.screenshot(path)).convert("RGB")).astype(int)
    return shot[int(top) :, int(left) :]


def wait_drawn(browser, timeout: float = 120.0) -> float:
    """Seconds until the viewer shows the map at full brightness (software WebGL starts
    viser's client dim and takes a while)."""
    start = time.time()
    while time.time() - start < timeout:
        if viewer_pixels(browser, SHOTS / "loading.png").mean() > 30:
            return time.time() - start
        time.sleep(0.5)
    raise AssertionError("the map was not drawn")


def bluish(pixels: np.ndarray) -> np.ndarray:
    """Where the pixels are CT blue (lit figures are lighter than the team colour)."""
    r, g, b = pixels[..., 0], pixels[..., 1], pixels[..., 2]
    return (b > 150) & (b > r + 60) & (b > g + 25)


def ct0(base, sid):
    return next(
        p for p in call(base, "GET", f"/api/sessions/{sid}")["players"] if p["name"] == "CT0"
    )


def screen_of(browser, world, point) -> tuple[float, float]:
    """Page pixel of a world point under the viewer's initial top-down camera."""
    box = browser.js(
        "(() => { const r = document.getElementById('viewer').getBoundingClientRect();"
        " return [r.left, r.top, r.width, r.height]; })()"
    )
    left, top, width, height = box
    centre = world.centres.mean(axis=0)[:2]
    half = (CAMERA_HEIGHT - point[2] * SCALE) * np.tan(CAMERA_FOV / 2)  # scene units
    px = (point[:2] - centre) * SCALE / half * (height / 2)
    return left + width / 2 + px[0], top + height / 2 - px[1]


def test_watch_drag_play_and_record(service, browser, dust2):
    SHOTS.mkdir(parents=True, exist_ok=True)
    start = open_ground(dust2) + [0.0, -150.0, 0.0]
    t_spawn = dust2.centres[dust2.areas_of_place("TSpawn")[0]]
    setup = {
        "bombsite": "A",
        "players": [
            {"team": "CT", "position": start.tolist(), "yaw": 90.0},
            {"team": "T", "position": t_spawn.tolist()},
        ],
    }
    body = {"setup": setup, "default_source": "idle", "auto_restart": False}
    sid = call(service, "POST", "/api/sessions", body)["id"]
    call(service, "PUT", f"/api/sessions/{sid}/clock", {"paused": True})
    browser.goto(f"{service}/#session={sid}", settle=1)
    wait_drawn(browser)
    assert browser.js("localStorage.getItem('session')") == sid
    options = browser.js(
        "[...document.querySelectorAll('#default-source option')].map(o => o.value)"
    )
    assert options == [s for s in call(service, "GET", "/api/sources") if s != "human"]
    viewer = viewer_pixels(browser, SHOTS / "page.png")
    assert len(np.unique(viewer.reshape(-1, 3), axis=0)) > 200  # the map is drawn
    assert bluish(viewer).sum() > 20  # the CT figure
    canvas = "document.getElementById('viewer').contentDocument.querySelector('canvas') !== null"
    assert browser.js(canvas)

    # drag CT0 300 units west
    target = start + [-300.0, 0.0, 0.0]
    top = [0.0, 0.0, 72.0]  # the top of the figure, which the camera sees
    browser.drag(screen_of(browser, dust2, start + top), screen_of(browser, dust2, target + top))
    time.sleep(1.0)
    browser.screenshot(SHOTS / "dragged.png")
    moved = np.array(ct0(service, sid)["position"])
    assert np.linalg.norm(moved[:2] - target[:2]) < 120, (moved, target)
    assert dust2.area_at(moved)[0] >= 0  # on the nav mesh

    # take control of CT0 and hold W
    call(service, "PUT", f"/api/sessions/{sid}/clock", {"paused": False})
    browser.js("document.querySelector('[data-take=CT0]').click()")
    wait_for(lambda: ct0(service, sid)["source"] == "human")
    before = np.array(ct0(service, sid)["position"])
    browser.key("keyDown", "KeyW", "w")
    time.sleep(1.0)
    browser.key("keyUp", "KeyW", "w")
    after = np.array(ct0(service, sid)["position"])
    browser.screenshot(SHOTS / "playing.png")
    assert np.linalg.norm(after[:2] - before[:2]) > 80  # it ran
    browser.js("document.querySelector('[data-take=CT0]').click()")

    # record a clip and open it offline
    def tick() -> int:
        return call(service, "GET", f"/api/sessions/{sid}")["tick"]

    record = "document.getElementById('record')"
    browser.js(f"{record}.click()")
    wait_for(lambda: browser.js(f"{record}.textContent") == "Stop recording")
    started = tick()
    wait_for(lambda: tick() >= started + 128, timeout=30)  # a game second, however slow
    browser.js(f"{record}.click()")
    wait_for(lambda: call(service, "GET", f"/api/sessions/{sid}/clips"))
    clips = call(service, "GET", f"/api/sessions/{sid}/clips")
    state = call(service, "GET", f"/api/sessions/{sid}")
    assert len(clips) == 1 and clips[0]["seconds"] > 0.5, (clips, state)
    browser.goto(f"{service}/api/clips/{clips[0]['id']}/clip.html", settle=10)
    assert browser.js("typeof window.__VISER_EMBED_DATA__") == "string"
    clip = np.asarray(Image.open(browser.screenshot(SHOTS / "clip.png")).convert("RGB"))
    assert len(np.unique(clip.reshape(-1, 3), axis=0)) > 200
