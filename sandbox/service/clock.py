"""The real-time clock of a session: a thread that steps the game at 128 Hz × speed and catches
up when it falls behind, and a second one that redraws the view at 30 Hz.

The ticks thread only gathers each frame (under the game's lock, cheap); sending it to the
viewers (viser's messages, several ms) happens on the drawing thread, outside the lock, so a
redraw never delays a tick."""

from __future__ import annotations

import contextlib
import math
import sys
import threading
import time
from collections import deque
from dataclasses import dataclass, field
from typing import Protocol

from simulator.constants import TICK_RATE

from .errors import SessionError

DRAW_HZ = 30.0
SPEEDS = (0.25, 8.0)
LATE_MS = 20.0  # a tick later than this is kept with the time it ran, to find what held it up
MAX_CATCH_UP = 64  # ticks stepped at once before the loop gives up on real time
# How long another thread may hold the GIL before the clock gets it back. Python's 5 ms
# default lets a viewer's redraw or a request delay ticks by tens of ms (a 2-minute soak:
# worst lag 27 ms at 5 ms, 9 ms at 1 ms); the setting is per process.
GIL_SWITCH_S = 0.001


class LagHistogram:
    """Every tick's lag in 0.1 ms bins up to 1 s (later ones in the last bin): percentiles
    over a whole run in constant memory (an hour at 128 Hz is 460 000 ticks)."""

    BIN_MS, BINS = 0.1, 10_001

    def __init__(self):
        self.counts = [0] * self.BINS
        self.total = 0

    def add(self, lag_ms: float) -> None:
        self.counts[min(max(int(lag_ms / self.BIN_MS), 0), self.BINS - 1)] += 1
        self.total += 1

    def percentile(self, q: float) -> float:
        """The upper edge of the bin holding the q-th percentile (0 with no ticks)."""
        need, seen = q / 100.0 * self.total, 0
        for i, n in enumerate(self.counts):
            seen += n
            if n and seen >= need:
                return (i + 1) * self.BIN_MS
        return 0.0

    def over(self, lag_ms: float) -> int:
        """How many ticks were at least lag_ms late (to the bin)."""
        return sum(self.counts[math.ceil(lag_ms / self.BIN_MS) :])


@dataclass
class Clock:
    speed: float = 1.0
    paused: bool = False
    worst_lag_ms: float = 0.0  # the latest a tick ran behind its real-time schedule
    ticks_run: int = 0
    lags: LagHistogram = field(default_factory=LagHistogram)  # every tick's, since reset_lag
    late: deque = field(default_factory=lambda: deque(maxlen=1 << 14))  # (time.time(), lag ms)

    def set(self, speed: float | None = None, paused: bool | None = None) -> None:
        if speed is not None and not SPEEDS[0] <= speed <= SPEEDS[1]:
            raise SessionError(f"speed must lie in {SPEEDS[0]}..{SPEEDS[1]}, got {speed}")
        if speed is not None:
            self.speed = float(speed)
        if paused is not None:
            self.paused = bool(paused)

    def record_lag(self, lag_ms: float) -> None:
        self.worst_lag_ms = max(self.worst_lag_ms, lag_ms)
        self.lags.add(lag_ms)
        if lag_ms > LATE_MS:
            self.late.append((time.time(), lag_ms))

    def reset_lag(self) -> None:
        self.worst_lag_ms = 0.0
        self.lags = LagHistogram()
        self.late.clear()


class Game(Protocol):
    """What the loop drives; it calls these holding the game's lock."""

    lock: threading.RLock
    round: int  # changes when a new round starts

    def running(self) -> bool: ...  # the round is not over

    def tick(self) -> None: ...

    def waiting(self, now: float) -> None: ...  # paused or the round over

    def housekeep(self) -> None: ...  # after every pass

    def frame(self, now: float) -> object: ...  # what the view shows now

    def show(self, frame: object, now: float) -> None: ...  # called without the lock


class GameLoop:
    """Runs a game on a thread of its own. A failure inside the loop pauses the clock and is
    kept in `error`, instead of silently ending the thread."""

    def __init__(self, game: Game, clock: Clock, name: str):
        self.game, self.clock = game, clock
        self.error: str | None = None
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name=name, daemon=True)
        self._drawer = threading.Thread(target=self._draw, name=f"{name}-draw", daemon=True)
        self._frame: tuple[object, float] | None = None  # the latest one, not yet shown
        self._frame_ready = threading.Event()

    def start(self) -> None:
        sys.setswitchinterval(min(sys.getswitchinterval(), GIL_SWITCH_S))
        self._thread.start()
        self._drawer.start()

    def stop(self) -> None:
        self._stop.set()
        self._frame_ready.set()
        self._thread.join(timeout=2.0)
        self._drawer.join(timeout=2.0)

    def _run(self) -> None:
        start, done, epoch = 0.0, 0, None  # tick `done` is due at start + done / rate
        last_draw, wait = 0.0, 0.0
        while not self._stop.is_set():
            with self.game.lock, self._pause_on_error():
                now = time.perf_counter()
                if self.clock.paused or not self.game.running():
                    self.game.waiting(now)
                    epoch = None  # the round goes on (or anew) on time
                else:
                    if epoch != (self.game.round, self.clock.speed):
                        # a new round or speed: a schedule from now (an edit that restarts
                        # the round, however long it took, delays no tick of a running one)
                        start, done, epoch = now, 0, (self.game.round, self.clock.speed)
                    start, done = self._catch_up(start, done)
                self.game.housekeep()
                if now - last_draw >= 1.0 / DRAW_HZ:
                    self._frame = (self.game.frame(now), now)  # replaces one not yet shown
                    self._frame_ready.set()
                    last_draw = now
                wait = start + done / (TICK_RATE * self.clock.speed) - time.perf_counter()
            time.sleep(min(max(wait, 0.0005), 0.01))

    def _catch_up(self, start: float, done: int) -> tuple[float, int]:
        """Step the ticks due by now; returns the (possibly restarted) schedule."""
        rate = TICK_RATE * self.clock.speed
        now = time.perf_counter()
        due = int((now - start) * rate) + 1
        if due - done > MAX_CATCH_UP:  # fell far behind: restart the schedule
            start, done, due = now, 0, 1
        while done < due and self.game.running():
            self.clock.record_lag((time.perf_counter() - (start + done / rate)) * 1e3)
            self.game.tick()
            done += 1
        return start, done

    def _draw(self) -> None:
        while not self._stop.is_set():
            self._frame_ready.wait()
            self._frame_ready.clear()
            latest, self._frame = self._frame, None
            if latest is not None:
                with self._pause_on_error():
                    self.game.show(*latest)

    @contextlib.contextmanager
    def _pause_on_error(self):
        try:
            yield
        except Exception as exc:  # noqa: BLE001 - any failure must keep the loop alive
            self.clock.paused = True
            self.error = f"{type(exc).__name__}: {exc}"
