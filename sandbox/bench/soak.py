"""`mlmove bench soak`: the service for N minutes under the traffic people make, watching for
leaks, lag and errors.

One 5 v 5 MLMove session in random mode (rounds restart on their own) at the chosen speed;
every 3 s a viewer joins or leaves and a human takes CT0 for a second of keys and lets go;
every 10 s an edit (a player moved, the bombsite switched, a restart). Reports the process's
resident memory growth from the end of the warm-up, the worst tick lag over the whole run, and
the errors: failed requests, dropped sockets and game-loop failures.
"""

from __future__ import annotations

import asyncio
import json
import time
import urllib.error
import urllib.request

import websockets

from sandbox.service.proxy import SUBPROTOCOL

from .serve import MLMOVE_5V5, post_json, running_service

CYCLE_S = 3.0
EDIT_EVERY = 10.0


def _rss_mib() -> float:
    with open("/proc/self/status") as f:
        kib = next(int(line.split()[1]) for line in f if line.startswith("VmRSS:"))
    return kib / 1024


def _request(base: str, method: str, path: str, body: dict | None = None) -> int:
    data = None if body is None else json.dumps(body).encode()
    req = urllib.request.Request(
        base + path, data, {"Content-Type": "application/json"}, method=method
    )
    try:
        with urllib.request.urlopen(req, timeout=30) as r:
            return r.status
    except urllib.error.HTTPError as exc:
        return exc.code


def bench_soak(minutes: float = 2.0, speed: float = 1.0, warmup: float = 10.0) -> dict:
    with running_service() as (app, base):
        created = post_json(base, "/api/sessions", MLMOVE_5V5)
        session = app.state.manager.get(created["id"])
        session.set_clock(speed=speed)
        return asyncio.run(_soak(base, session, minutes * 60.0, warmup))


async def _soak(base: str, session, seconds: float, warmup: float) -> dict:
    ws_base = base.replace("http://", "ws://")
    errors: list[str] = []
    await asyncio.sleep(warmup)
    session.clock.reset_lag()
    rss0, t0, next_edit, cycle, edits = _rss_mib(), time.monotonic(), EDIT_EVERY, 0, 0
    ticks0 = session.clock.ticks_run
    viewer = None
    while time.monotonic() - t0 < seconds:
        cycle += 1
        if viewer is None:
            viewer = asyncio.create_task(_view(f"{ws_base}/viewer/{session.id}", errors))
        else:
            viewer.cancel()
            viewer = None
        await _play(f"{ws_base}/api/sessions/{session.id}/control/CT0", errors)
        if time.monotonic() - t0 >= next_edit:
            await asyncio.to_thread(_edit, base, session.id, edits, errors)
            next_edit, edits = next_edit + EDIT_EVERY, edits + 1
        await asyncio.sleep(max(CYCLE_S - 1.0, 0.0))
        if session.loop.error:
            errors.append(f"game loop: {session.loop.error}")
            break
    if viewer is not None:
        viewer.cancel()
    wall = time.monotonic() - t0
    rss1 = _rss_mib()
    return {
        "minutes": wall / 60.0,
        "speed": session.clock.speed,
        "rss_start_mib": rss0,
        "rss_end_mib": rss1,
        "rss_growth_percent": (rss1 - rss0) / rss0 * 100.0,
        "worst_tick_lag_ms": session.clock.worst_lag_ms,
        "ticks_run": session.clock.ticks_run - ticks0,
        "ticks_per_second": (session.clock.ticks_run - ticks0) / wall,  # 128 × speed: real time
        "cycles": cycle,
        "edits": edits,
        "errors": len(errors),
        "first_errors": errors[:5],
    }


async def _view(url: str, errors: list[str]) -> None:
    """A viewer that watches until cancelled."""
    try:
        async with websockets.connect(url, subprotocols=[SUBPROTOCOL], max_size=None) as ws:
            while True:
                await ws.recv()
    except asyncio.CancelledError:
        raise
    except Exception as exc:  # a dropped viewer is an error of the service
        errors.append(f"viewer: {exc!r}")


async def _play(url: str, errors: list[str]) -> None:
    """A human holds W for a second at 60 Hz, then lets go (the player goes back). The
    service closing the socket while keys still come is an error."""
    try:
        async with websockets.connect(url) as ws:
            for seq in range(60):
                await ws.send(json.dumps({"seq": seq, "keys": ["w"], "dyaw": 0.5}))
                await asyncio.sleep(1 / 60)
    except websockets.exceptions.InvalidStatus as exc:
        errors.append(f"control refused: {exc}")
    except websockets.exceptions.ConnectionClosed as exc:
        errors.append(f"control closed while playing: {exc}")


def _edit(base: str, sid: str, k: int, errors: list[str]) -> None:
    path = f"/api/sessions/{sid}"
    method, sub, body = (
        ("PUT", "/players/T0", {"yaw": float(k * 37 % 360 - 180)}),
        ("PUT", "/bombsite", {"bombsite": "AB"[k % 2]}),
        ("POST", "/reset", {"new_random": True}),
    )[k % 3]
    status = _request(base, method, path + sub, body)
    if status >= 500 or (status >= 400 and sub != "/players/T0"):  # T0 may be dead: a 400
        errors.append(f"{method} {sub}: {status}")
