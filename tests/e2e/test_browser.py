"""The sandbox in a real headless Chromium against the real service on loopback: the page shows
the map and players, a player dragged in the viewer lands where it was dropped, keys move a
player under human control, and a recorded clip plays from its standalone HTML page.

Screenshots go to build/screenshots/ (look at them)."""

import json
import time
import urllib.error
import urllib.request
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from sandbox.bench.browser import CHROMIUM, Browser, click, set_input, text
from sandbox.bench.page import bluish, until_drawn, view_pixels, watch_start_up
from sandbox.bench.serve import running_service
from sandbox.view.scene import CAMERA_FOV, CAMERA_HEIGHT, SCALE, view_centre
from simulator.constants import HALF_WIDTH
from simulator.scenario import nearest_valid_point
from tests.simulator.helpers import open_ground
from tests.waiting import wait_for

SHOTS = Path(__file__).resolve().parents[2] / "build" / "screenshots"

pytestmark = [
    pytest.mark.browser,
    pytest.mark.skipif(CHROMIUM is None, reason="chromium is not installed"),
]


@pytest.fixture(scope="module")
def served():
    with running_service() as (app, base):  # uvicorn as `mlmove serve` runs it
        yield app, base


@pytest.fixture(scope="module")
def service(served):
    return served[1]


@pytest.fixture(scope="module")
def browser():
    SHOTS.mkdir(parents=True, exist_ok=True)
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


def rect(browser, selector: str) -> list[float]:
    """left, top, width, height of an element of the page."""
    return browser.js(
        f"(() => {{ const r = document.querySelector({json.dumps(selector)})"
        ".getBoundingClientRect(); return [r.left, r.top, r.width, r.height]; })()"
    )


def ct0(base, sid):
    return next(
        p for p in call(base, "GET", f"/api/sessions/{sid}")["players"] if p["name"] == "CT0"
    )


def screen_of(browser, world, point) -> tuple[float, float]:
    """Page pixel of a world point under the viewer's initial top-down camera."""
    left, top, width, height = rect(browser, "#viewer")
    centre = view_centre(world)[:2]
    half = (CAMERA_HEIGHT - point[2] * SCALE) * np.tan(CAMERA_FOV / 2)  # scene units
    px = (point[:2] - centre) * SCALE / half * (height / 2)
    return left + width / 2 + px[0], top + height / 2 - px[1]


def test_the_map_and_players_show_in_2d_while_the_3d_view_loads(service, browser, dust2):
    at = open_ground(dust2)
    setup = {"bombsite": "B", "players": [{"team": "CT", "position": at.tolist()}]}
    body = {"setup": setup, "default_source": "idle", "paused": True}
    sid = call(service, "POST", "/api/sessions", body)["id"]
    # Hold the 3-D viewer's requests (a slow client): unheld it can take over within a second of
    # the 2-D map, too soon to look at the map reliably.
    browser.send("Fetch.enable", patterns=[{"urlPattern": f"{service}/viewer/*"}])
    try:
        browser.send("Page.navigate", url=f"{service}/#session={sid}")
        wait_for(lambda: browser.js("document.getElementById('loading') !== null"))

        def dot() -> np.ndarray | None:
            assert not browser.js("document.getElementById('loading').hidden"), "no 2-D map seen"
            left, top, _, _ = rect(browser, "#viewer")
            blue = np.argwhere(bluish(view_pixels(browser, SHOTS / "preview.png")))
            return blue.mean(axis=0)[::-1] + [left, top] if len(blue) > 20 else None

        found = []
        wait_for(lambda: found.append(dot()) or found[-1] is not None, timeout=30)
        assert np.abs(found[-1] - screen_of(browser, dust2, at)).max() < 12  # framed as 3-D
    finally:
        browser.send("Fetch.disable")  # lets the held requests go on
    wait_for(lambda: browser.js("document.getElementById('loading').hidden"), timeout=60)


def test_watch_drag_play_and_record(service, browser, dust2):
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
    shown = watch_start_up(browser, f"{service}/#session={sid}")
    assert shown["map_seconds"] <= shown["players_seconds"] < shown["view_3d_seconds"], shown
    assert browser.js("localStorage.getItem('session')") == sid
    options = browser.js(
        "[...document.querySelectorAll('#default-source option')].map(o => o.value)"
    )
    assert options == [s for s in call(service, "GET", "/api/sources") if s != "human"]
    viewer = view_pixels(browser, SHOTS / "page.png")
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


def messages(browser) -> list[str]:
    return browser.js(
        "[...document.querySelectorAll('#messages .message span')].map(s => s.textContent)"
    )


def red_added(with_lines: np.ndarray, without: np.ndarray) -> int:
    """Pixels that the overlays add in a saturated red (the first enemy's lines; the other
    overlays are white, yellow and mint, the bomb's red is in both pictures)."""
    a, b = with_lines.astype(int), without.astype(int)
    r, g, bl = a[..., 0], a[..., 1], a[..., 2]
    changed = np.abs(a - b).max(axis=-1) > 40
    return int((changed & (r > 150) & (r > 2 * g) & (r > 2 * bl)).sum())


def test_page_state_feedback_setup_timeline_selection_and_legend(served, browser, dust2):
    app, base = served
    here = open_ground(dust2)
    setup = {
        "bombsite": "A",
        "players": [
            {"team": "CT", "position": here.tolist(), "yaw": 90.0},
            {"team": "T", "position": dust2.centres[dust2.areas_of_place("TSpawn")[0]].tolist()},
        ],
    }
    body = {"setup": setup, "default_source": "mlmove", "auto_restart": False, "paused": True}
    sid = call(base, "POST", "/api/sessions", body)["id"]
    watch_start_up(browser, f"{base}/#session={sid}")
    api = lambda: call(base, "GET", f"/api/sessions/{sid}")  # noqa: E731

    # one state: the HUD over the view and the player table show the session as it is
    state = api()
    wait_for(lambda: f"tick {state['tick']}" in text(browser, "#hud-clock"))
    rows = browser.js(
        "[...document.querySelectorAll('#players tbody tr')].map(r => r.dataset.select)"
    )
    assert rows == [p["name"] for p in state["players"]] == ["CT0", "T0"]

    # the model's arrows for the selected MLMove player, the legend's swatches
    call(base, "POST", f"/api/sessions/{sid}/step", {"ticks": 32})
    time.sleep(1.5)
    pixels = view_pixels(browser, SHOTS / "arrows.png")
    cx, cy = screen_of(browser, dust2, here + [0.0, 0.0, 76.0])
    left, top, _, _ = rect(browser, "#viewer")
    # the arrows' mint, lit from above: bright, green over red (the white label is neither)
    mint = lambda px: ((px[:, 1] > 220) & (px[:, 1] - px[:, 0] >= 8)).sum()  # noqa: E731
    shown = mint(ring_pixels(pixels, cx - left, cy - top, 6, 60))
    call(base, "PUT", f"/api/sessions/{sid}/view", {"overlay_team": "none"})
    time.sleep(1.5)
    bare = view_pixels(browser, SHOTS / "no-arrows.png")
    assert shown > 10 and shown > 5 * mint(ring_pixels(bare, cx - left, cy - top, 6, 60))
    # the CTs' probability lines for T0 in T0's saturated red (they once came out grey, then pastel)
    assert red_added(pixels, bare) > 10
    call(base, "PUT", f"/api/sessions/{sid}/view", {"overlay_team": "CT"})
    wait_for(lambda: browser.js("document.querySelectorAll('#legend .swatch').length") > 5)
    browser.js("document.querySelector('#legend label.enemy').scrollIntoView()")
    left, top, width, height = rect(browser, "#legend label.enemy .swatch")
    swatch = (left + width / 2, top + height / 2)
    page = np.asarray(Image.open(browser.screenshot(SHOTS / "legend.png")).convert("RGB")).astype(
        int
    )
    t0_colour = call(base, "GET", "/api/legend")["enemies"][0]
    assert np.abs(page[int(swatch[1]), int(swatch[0])] - t0_colour).max() < 30

    # click a player to select it
    t_spawn = np.array(state["players"][1]["position"])
    x, y = screen_of(browser, dust2, t_spawn + [0.0, 0.0, 72.0])
    browser.mouse("mouseMoved", x, y, button="none", buttons=0)
    browser.mouse("mousePressed", x, y)
    browser.mouse("mouseReleased", x, y)
    wait_for(lambda: api()["view"]["selected"] == "T0")
    wait_for(
        lambda: browser.js("document.querySelector('#players tr.selected').dataset.select") == "T0"
    )

    # the wheel zooms about the pointer: over T0, the camera comes down towards T0
    viewer = app.state.manager.get(sid).viewer

    def camera() -> dict:
        return viewer.cameras()[0]

    height, look0 = camera()["position"][2], camera()["look_at"][:2]
    for _ in range(3):
        browser.send("Input.dispatchMouseEvent", type="mouseWheel", x=x, y=y, deltaX=0, deltaY=-200)
        time.sleep(0.3)
    wait_for(lambda: camera()["position"][2] < height * 0.7)
    toward = t_spawn[:2] * SCALE - look0
    assert np.dot(camera()["look_at"][:2] - look0, toward) > 0  # moved towards the pointer
    call(base, "POST", f"/api/sessions/{sid}/zoom", {"x": 0.0, "y": 0.0, "factor": 5.0})

    # feedback stays: an error survives many refreshes until dismissed
    set_input(browser, "#scenario-name", "")
    click(browser, "#save-setup")
    wait_for(lambda: any("Save failed" in m for m in messages(browser)))
    time.sleep(2.5)  # five refreshes of the page
    assert any("Save failed" in m for m in messages(browser))
    click(browser, "#messages .error .dismiss")
    assert not any("Save failed" in m for m in messages(browser))

    # edit mode: the saved setup has the setup's clock, not the live one
    call(base, "POST", f"/api/sessions/{sid}/step", {"ticks": 256})
    click(browser, "#edit")
    wait_for(lambda: api()["editing"] and api()["tick"] == 0)
    set_input(browser, "#time-left", 25)
    wait_for(lambda: api()["setup_time_left"] == 25.0)
    set_input(browser, "#scenario-name", "e2e-setup")
    click(browser, "#save-setup")
    saved = app.state.config.scenarios_dir / "e2e-setup.json"
    wait_for(lambda: saved.exists())
    assert json.loads(saved.read_text())["time_left"] == 25.0
    browser.screenshot(SHOTS / "editing.png")
    click(browser, "#edit")  # Start
    wait_for(lambda: not api()["editing"] and not api()["paused"])
    call(base, "PUT", f"/api/sessions/{sid}/clock", {"paused": True})

    # rewind on the timeline, then play on: another, valid continuation
    start = api()["tick"]
    call(base, "POST", f"/api/sessions/{sid}/step", {"ticks": 384})
    first = api()
    set_input(browser, "#scrub", start + 128)
    wait_for(lambda: api()["tick"] <= start + 128)
    back = api()
    assert back["paused"] and back["timeline"]["last"] == back["tick"]
    call(base, "POST", f"/api/sessions/{sid}/step", {"ticks": first["tick"] - back["tick"]})
    again = api()
    assert again["tick"] == first["tick"]
    moved = [np.array(p["position"]) for p in again["players"]]
    assert any(
        np.linalg.norm(a - np.array(p["position"])) > 1.0
        for a, p in zip(moved, first["players"], strict=True)
    )
    # on walkable ground: within a player's width of a nav area (players may stand in the
    # corners that the nav areas leave out; the model's do)
    assert all(np.linalg.norm(p - nearest_valid_point(dust2, p)) <= 2 * HALF_WIDTH for p in moved)
    browser.screenshot(SHOTS / "timeline.png")

    # "New session" replaces this one; nothing of it stays on the page
    click(browser, "#new-session")
    wait_for(lambda: browser.js("location.hash") != f"#session={sid}", timeout=30)
    new = browser.js("location.hash").split("=")[1]
    with pytest.raises(urllib.error.HTTPError):
        call(base, "GET", f"/api/sessions/{sid}")
    until_drawn(browser)
    fresh = call(base, "GET", f"/api/sessions/{new}")
    wait_for(
        lambda: (
            len(browser.js("[...document.querySelectorAll('#players tbody tr')]"))
            == len(fresh["players"])
        )
    )
    names = browser.js(
        "[...document.querySelectorAll('#players tbody tr')].map(r => r.dataset.select)"
    )
    assert names == [p["name"] for p in call(base, "GET", f"/api/sessions/{new}")["players"]]
    assert browser.js("document.getElementById('clips').children.length") == 0


def ring_pixels(pixels: np.ndarray, cx: float, cy: float, inner: float, outer: float) -> np.ndarray:
    """The pixels between two radii around a point."""
    ys, xs = np.mgrid[: pixels.shape[0], : pixels.shape[1]]
    d = np.hypot(xs - cx, ys - cy)
    return pixels[(d >= inner) & (d <= outer)]
