"""`mlmove bench soak`: the service for N minutes under the traffic people make, watching for
leaks, lag and errors.

One 5 v 5 MLMove session in random mode (rounds restart on their own) at the chosen speed;
every 3 s a viewer joins or leaves and a human takes CT0 for a second of keys and lets go
(every 4th time flooding 1000 messages a second);
every 10 s an edit (a player moved, the bombsite switched, a restart). The traffic comes from
a child process, as a browser's would. Reports the resident memory growth of the service and
its session's viewer process from the end of the warm-up, the worst and 99th-percentile tick
lag (how late a tick of a running round started against its 128 Hz × speed schedule; a round an
edit restarts is on a new schedule) until the traffic ends, the garbage collector's pauses per
generation, and the errors: failed requests, dropped sockets, game-loop failures and errors in
the service's log. A line a minute on
stderr shows them so far.
Stalls (runs of ticks over 20 ms late) are counted, and the worst listed with what the traffic
started just before and where the CPU went meanwhile (the machine's stolen time, the service's
busiest threads), to tell what holds the ticks up.
"""

from __future__ import annotations

import asyncio
import bisect
import concurrent.futures
import contextlib
import gc
import json
import logging
import multiprocessing
import os
import sys
import threading
import time
import urllib.error
import urllib.request

import websockets

from .machine import Samples, rss_mib
from .serve import MLMOVE_5V5, post_json, running_service, viewing

CYCLE_S = 3.0
EDIT_EVERY = 10.0
BEFORE_S = 1.5  # s of traffic listed before a stall
SAMPLE_S = 0.1  # how often the traffic's process reads the service's CPU use from /proc
PAGE_RATE, FLOOD_RATE = 60, 1000  # control messages per second: the page's, every 4th cycle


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


class GcPauses:
    """How long Python's garbage collections stop the service, per generation (gc.callbacks):
    the suspect for rare late ticks."""

    def __init__(self):
        self.started = 0.0
        self.count = [0, 0, 0]
        self.worst_ms = [0.0, 0.0, 0.0]

    def __call__(self, phase: str, info: dict) -> None:
        if phase == "start":
            self.started = time.perf_counter()
            return
        g = info["generation"]
        self.count[g] += 1
        self.worst_ms[g] = max(self.worst_ms[g], (time.perf_counter() - self.started) * 1e3)

    def summary(self) -> dict:
        return {
            "gc_collections": list(self.count),
            "gc_worst_ms": [round(w, 2) for w in self.worst_ms],
        }


class LoggedErrors(logging.Handler):
    """What the service logs as errors (asyncio's "Task exception was never retrieved",
    uvicorn's "Exception in ASGI application"): a clean run leaves a clean log."""

    LOGGERS = ("asyncio", "uvicorn.error")

    def __init__(self):
        super().__init__(logging.ERROR)
        self.messages: list[str] = []

    def emit(self, record: logging.LogRecord) -> None:
        self.messages.append(f"log: {record.getMessage()[:160]}")

    @contextlib.contextmanager
    def watching(self):
        loggers = [logging.getLogger(name) for name in self.LOGGERS]
        for logger in loggers:
            logger.addHandler(self)
        try:
            yield self
        finally:
            for logger in loggers:
                logger.removeHandler(self)


def bench_soak(minutes: float = 2.0, speed: float = 1.0, warmup: float = 10.0) -> dict:
    """The service runs here; the traffic comes from a child process, as a browser's would,
    so what is measured (memory, tick lag) is the service's alone."""
    with running_service() as (app, base):
        created = post_json(base, "/api/sessions", MLMOVE_5V5)
        session = app.state.manager.get(created["id"])
        session.set_clock(speed=speed)
        begin = time.time() + warmup  # the child's start-up falls in the warm-up
        end = begin + minutes * 60.0
        spawn = multiprocessing.get_context("spawn")
        with concurrent.futures.ProcessPoolExecutor(1, mp_context=spawn) as pool:
            pids = (os.getpid(), session.viewer.pid)  # the service and the session's viewer
            traffic = pool.submit(make_traffic, base, session.id, end, pids)
            time.sleep(max(begin - time.time(), 0.0))
            session.clock.reset_lag()
            rss0, ticks0, t0 = rss_mib(*pids), session.clock.ticks_run, time.monotonic()
            t0_wall = time.time()
            names = _thread_names()
            pauses = GcPauses()
            gc.callbacks.append(pauses)
            try:
                with LoggedErrors().watching() as logged:
                    while time.time() < end:  # a line a minute, so a cut-short run still tells
                        with contextlib.suppress(concurrent.futures.TimeoutError):
                            traffic.result(timeout=min(60.0, max(end - time.time(), 0.01)))
                        if traffic.done():  # it failed (result() below says how)
                            break
                        _progress(
                            time.monotonic() - t0, rss_mib(*pids) / rss0, session.clock, pauses
                        )
                    # the ticks' figures as the traffic ends: its samples, once back, take
                    # the GIL to unpickle (an hour's delayed a tick by 26 ms) and hold memory
                    wall, ticks = time.monotonic() - t0, session.clock.ticks_run
                    worst, p99 = session.clock.worst_lag_ms, session.clock.lags.percentile(99)
                    late, t1_wall = list(session.clock.late), time.time()
                    made = traffic.result()
            finally:
                gc.callbacks.remove(pauses)
        names.update(_thread_names())
        # as the traffic's process read it at its end: the samples it sends back would add
        # tens of MB here (an hour's took 90 MB)
        rss1 = made["cpu"].rss_mib[-1]
        errors = (
            made["errors"]
            + logged.messages
            + ([f"game loop: {session.loop.error}"] if session.loop.error else [])
        )
        return {
            "minutes": wall / 60.0,
            "speed": session.clock.speed,
            "rss_start_mib": rss0,
            "rss_end_mib": rss1,
            "rss_growth_percent": (rss1 - rss0) / rss0 * 100.0,
            "worst_tick_lag_ms": worst,
            "p99_tick_lag_ms": p99,
            "ticks_run": ticks - ticks0,
            "ticks_per_second": (ticks - ticks0) / wall,  # 128 × speed
            **pauses.summary(),
            "cycles": made["cycles"],
            "edits": made["edits"],
            "errors": len(errors),
            "first_errors": errors[:5],
            "cpu": made["cpu"].between(t0_wall, t1_wall, names),  # the whole run
            **stalls(late, made["events"], t0_wall, made["cpu"], names),
        }


def _thread_names() -> dict[int, str]:
    return {t.native_id: t.name for t in threading.enumerate() if t.native_id is not None}


def stalls(
    late,
    events: list[tuple[float, str]],
    t0: float,
    cpu: Samples | None = None,
    names: dict[int, str] | None = None,
    shown: int = 20,
) -> dict:
    """Late ticks (Clock.late) grouped into stalls (late ticks under 0.1 s apart), the worst
    `shown` of them with what the traffic started in the BEFORE_S seconds before each and,
    given CPU samples, where the CPU went while the ticks waited (from the stall's start, its
    first late tick's time less its lag, to its last late tick)."""
    groups: list[list[tuple[float, float]]] = []
    for at, lag in late:
        if groups and at - groups[-1][-1][0] < 0.1:
            groups[-1].append((at, lag))
        else:
            groups.append([(at, lag)])
    times = [t for t, _ in events]
    rows = []
    for group in sorted(groups, key=lambda g: -max(lag for _, lag in g))[:shown]:
        at, worst = group[0][0], max(lag for _, lag in group)
        first, last = bisect.bisect_left(times, at - BEFORE_S), bisect.bisect_right(times, at)
        row = {"at_s": round(at - t0, 2), "worst_ms": round(worst, 1), "late_ticks": len(group)}
        row["after"] = [f"{what}, {at - t:.2f} s before" for t, what in events[first:last]]
        if cpu is not None:
            row["cpu"] = cpu.between(at - group[0][1] / 1e3, group[-1][0], names or {})
        rows.append(row)
    return {"stalls": len(groups), "worst_stalls": rows}


def _progress(seconds: float, rss_ratio: float, clock, pauses: GcPauses) -> None:
    line = {
        "minutes": round(seconds / 60.0, 1),
        "rss_growth_percent": round((rss_ratio - 1.0) * 100.0, 2),
        "worst_tick_lag_ms": round(clock.worst_lag_ms, 2),
        **pauses.summary(),
    }
    print(json.dumps(line), file=sys.stderr, flush=True)


def make_traffic(base: str, sid: str, end: float, pids: tuple[int, int]) -> dict:
    """In the child process: the viewer, human and edit traffic until `end` (time.time()),
    and the CPU use of the service and its viewer (pids) sampled meanwhile."""
    return asyncio.run(_traffic(base, sid, end, pids))


async def _sample(pids: tuple[int, int], samples: Samples) -> None:
    while True:
        samples.take(pids[0], helpers=pids[1:])
        await asyncio.sleep(SAMPLE_S)


async def _traffic(base: str, sid: str, end: float, pids: tuple[int, int]) -> dict:
    ws_base = base.replace("http://", "ws://")
    errors: list[str] = []
    events: list[tuple[float, str]] = []  # (time.time(), what the traffic started doing)
    next_edit, cycle, edits, viewer = time.time() + EDIT_EVERY, 0, 0, None
    sampler = asyncio.create_task(_sample(pids, cpu := Samples()))
    while time.time() < end:
        cycle += 1
        if viewer is None:
            events.append((time.time(), "a viewer joins"))
            viewer = asyncio.create_task(_view(f"{ws_base}/viewer/{sid}", errors))
        else:
            events.append((time.time(), "the viewer leaves"))
            viewer.cancel()
            viewer = None
        rate = FLOOD_RATE if cycle % 4 == 0 else PAGE_RATE
        events.append((time.time(), f"a human plays CT0 ({rate} messages/s)"))
        await _play(f"{ws_base}/api/sessions/{sid}/control/CT0", rate, errors)
        events.append((time.time(), "the human lets go"))
        if time.time() >= next_edit:
            method, sub, _ = _edit_request(edits)
            events.append((time.time(), f"{method} {sub}"))
            await asyncio.to_thread(_edit, base, sid, edits, errors)
            next_edit, edits = next_edit + EDIT_EVERY, edits + 1
        await asyncio.sleep(max(CYCLE_S - 1.0, 0.0))
    if viewer is not None:
        viewer.cancel()
    sampler.cancel()
    return {"errors": errors, "cycles": cycle, "edits": edits, "events": events, "cpu": cpu}


async def _view(url: str, errors: list[str]) -> None:
    """A viewer that watches until cancelled."""
    try:
        async with viewing(url) as ws:
            while True:
                await ws.recv()
    except asyncio.CancelledError:
        raise
    except Exception as exc:  # a dropped viewer is an error of the service
        errors.append(f"viewer: {exc!r}")


async def _play(url: str, rate: int, errors: list[str]) -> None:
    """A human holds W for a second, sending `rate` messages (the page: 60; a flood: 1000),
    then lets go (the player goes back). The service closing the socket while keys still
    come is an error."""
    try:
        async with websockets.connect(url) as ws:
            for seq in range(rate):
                await ws.send(json.dumps({"seq": seq, "keys": ["w"], "dyaw": 0.5}))
                await asyncio.sleep(1 / rate)
    except websockets.exceptions.InvalidStatus as exc:
        errors.append(f"control refused: {exc}")
    except websockets.exceptions.ConnectionClosed as exc:
        errors.append(f"control closed while playing: {exc}")


def _edit_request(k: int) -> tuple[str, str, dict]:
    """The k-th edit: method, path under the session, body."""
    return (
        ("PUT", "/players/T0", {"yaw": float(k * 37 % 360 - 180)}),
        ("PUT", "/bombsite", {"bombsite": "AB"[k % 2]}),
        ("POST", "/reset", {"new_random": True}),
    )[k % 3]


def _edit(base: str, sid: str, k: int, errors: list[str]) -> None:
    path = f"/api/sessions/{sid}"
    method, sub, body = _edit_request(k)
    status = _request(base, method, path + sub, body)
    if status >= 500 or (status >= 400 and sub != "/players/T0"):  # T0 may be dead: a 400
        errors.append(f"{method} {sub}: {status}")
