"""`mlmove bench serve`: the real service on loopback with one 5 v 5 MLMove session at 128 Hz,
one connected viewer receiving its ~30 Hz scene updates, then a human player's key presses.

worst_tick_lag_ms: the latest any tick ran behind its real-time schedule over the window
    (p99_tick_lag_ms and ticks_over_10ms_late say whether that was one hiccup or a trend).
cpu_fraction_of_core: CPU time of the whole process (server, session, agents, model, viewer
    proxy and this benchmark's own clients) per wall second.
input_latency_ms: from sending a held-key message to receiving the acknowledgement that a
    tick applied it (a round trip, so an upper bound on press → applied).
"""

from __future__ import annotations

import asyncio
import contextlib
import json
import resource
import time
import urllib.request

import msgspec
import numpy as np
import websockets
from viser._messages import ViewerCameraMessage

from sandbox.service.app import ServiceConfig, create_app
from sandbox.service.proxy import SUBPROTOCOL
from sandbox.service.server import serving


def _cpu_seconds() -> float:
    usage = resource.getrusage(resource.RUSAGE_SELF)
    return usage.ru_utime + usage.ru_stime


def post_json(base: str, path: str, body: dict) -> dict:
    req = urllib.request.Request(
        base + path, json.dumps(body).encode(), {"Content-Type": "application/json"}
    )
    with urllib.request.urlopen(req, timeout=60) as r:
        return json.loads(r.read())


def viewer_hello() -> bytes:
    """The camera message a browser's viewer sends first: viser counts a connection as a
    client (one the session draws for) only once it has that camera."""
    camera = ViewerCameraMessage(
        wxyz=(1.0, 0.0, 0.0, 0.0),
        position=(0.0, 0.0, 10.0),
        fov=1.0,
        near=0.01,
        far=1000.0,
        image_height=1000,
        image_width=1600,
        look_at=(0.0, 0.0, 0.0),
        up_direction=(0.0, 1.0, 0.0),
    )
    return msgspec.msgpack.encode(camera.as_serializable_dict())


@contextlib.asynccontextmanager
async def viewing(url: str):
    """A websocket to a session's viewer that behaves as a browser's (see viewer_hello)."""
    async with websockets.connect(url, subprotocols=[SUBPROTOCOL], max_size=None) as ws:
        await ws.send(viewer_hello())
        yield ws


async def _watch(url: str, stop: asyncio.Event) -> int:
    """A viewer: receive scene messages until told to stop; returns the bytes received."""
    received = 0
    async with viewing(url) as ws:
        while not stop.is_set():
            with contextlib.suppress(TimeoutError):
                received += len(await asyncio.wait_for(ws.recv(), 0.5))
    return received


async def _press_keys(url: str, presses: int) -> list[float]:
    """Send held-key messages at 60 Hz; seconds from each send to its 'applied' ack."""
    sent, latencies = {}, []
    async with websockets.connect(url) as ws:

        async def acks():
            async for raw in ws:
                msg = json.loads(raw)
                if msg.get("applied") in sent:
                    latencies.append(time.perf_counter() - sent.pop(msg["applied"]))

        reader = asyncio.create_task(acks())
        for seq in range(presses):
            sent[seq] = time.perf_counter()
            keys = ["w"] if seq % 30 < 15 else ["a"]  # a new key state every quarter second
            await ws.send(json.dumps({"seq": seq, "keys": keys}))
            await asyncio.sleep(1 / 60)
        await asyncio.sleep(0.2)
        reader.cancel()
    return latencies


@contextlib.contextmanager
def running_service():
    """The real service on a free loopback port (folders in a temporary directory): yields
    (app, base URL) and stops it afterwards."""
    import tempfile
    from pathlib import Path

    tmp = Path(tempfile.mkdtemp(prefix="bench-serve-"))
    app = create_app(ServiceConfig(clips_dir=tmp / "clips", scenarios_dir=tmp / "scenarios"))
    with serving(app) as base:
        yield app, base


MLMOVE_5V5 = {"random": {"offense": 5, "defense": 5}, "default_source": "mlmove"}


def bench_serve(seconds: float = 60.0, warmup: float = 5.0, presses: int = 300) -> dict:
    with running_service() as (app, base):
        session = app.state.manager.get(post_json(base, "/api/sessions", MLMOVE_5V5)["id"])
        return asyncio.run(_measure(base, session, seconds, warmup, presses))


async def _measure(base: str, session, seconds: float, warmup: float, presses: int) -> dict:
    ws_base = base.replace("http://", "ws://")
    stop = asyncio.Event()
    viewer = asyncio.create_task(_watch(f"{ws_base}/viewer/{session.id}", stop))
    await asyncio.sleep(warmup)  # model sessions, numba caches, the viewer's first scene
    session.clock.reset_lag()
    ticks0, cpu0, t0 = session.clock.ticks_run, _cpu_seconds(), time.perf_counter()
    await asyncio.sleep(seconds)
    wall = time.perf_counter() - t0
    cpu, ticks = _cpu_seconds() - cpu0, session.clock.ticks_run - ticks0
    lag, lags = session.clock.worst_lag_ms, session.clock.lags
    session.restart()  # a fresh round, so the controlled player is alive while keys are pressed
    latencies = np.array(
        await _press_keys(f"{ws_base}/api/sessions/{session.id}/control/CT0", presses)
    )
    stop.set()
    viewer_bytes = await viewer
    return {
        "worst_tick_lag_ms": lag,
        "p99_tick_lag_ms": lags.percentile(99),
        "ticks_over_10ms_late": lags.over(10.0),
        "cpu_fraction_of_core": cpu / wall,
        "input_latency_ms": float(np.median(latencies) * 1e3),
        "input_latency_p99_ms": float(np.percentile(latencies, 99) * 1e3),
        "ticks_per_second": ticks / wall,
        "seconds": wall,
        "viewer_kib_per_second": viewer_bytes / 1024 / (wall + warmup),
        "key_messages_acknowledged": len(latencies),
        "agents": "10 x mlmove (5 v 5), rounds restart 3 s after they end",
    }
