"""The real-time clock of a session: a thread that steps the game at 128 Hz × speed, catches
up when it falls behind, and redraws the view at 30 Hz."""

from __future__ import annotations

import contextlib
import threading
import time
from collections import deque
from dataclasses import dataclass, field
from typing import Protocol

from simulator.constants import TICK_RATE

from .errors import SessionError

DRAW_HZ = 30.0
SPEEDS = (0.25, 8.0)
MAX_CATCH_UP = 64  # ticks stepped at once before the loop gives up on real time


@dataclass
class Clock:
    speed: float = 1.0
    paused: bool = False
    worst_lag_ms: float = 0.0  # the latest a tick ran behind its real-time schedule
    ticks_run: int = 0
    lags_ms: deque = field(default_factory=lambda: deque(maxlen=1 << 16))  # recent ticks'

    def set(self, speed: float | None = None, paused: bool | None = None) -> None:
        if speed is not None and not SPEEDS[0] <= speed <= SPEEDS[1]:
            raise SessionError(f"speed must lie in {SPEEDS[0]}..{SPEEDS[1]}, got {speed}")
        if speed is not None:
            self.speed = float(speed)
        if paused is not None:
            self.paused = bool(paused)

    def record_lag(self, lag_ms: float) -> None:
        self.worst_lag_ms = max(self.worst_lag_ms, lag_ms)
        self.lags_ms.append(lag_ms)

    def reset_lag(self) -> None:
        self.worst_lag_ms = 0.0
        self.lags_ms.clear()


class Game(Protocol):
    """What the loop drives; it calls these holding the game's lock."""

    lock: threading.RLock

    def running(self) -> bool: ...  # the round is not over

    def tick(self) -> None: ...

    def waiting(self, now: float) -> None: ...  # paused or the round over

    def housekeep(self) -> None: ...  # after every pass

    def draw(self, now: float) -> None: ...


class GameLoop:
    """Runs a game on a thread of its own. A failure inside the loop pauses the clock and is
    kept in `error`, instead of silently ending the thread."""

    def __init__(self, game: Game, clock: Clock, name: str):
        self.game, self.clock = game, clock
        self.error: str | None = None
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name=name, daemon=True)

    def start(self) -> None:
        self._thread.start()

    def stop(self) -> None:
        self._stop.set()
        self._thread.join(timeout=2.0)

    def _run(self) -> None:
        start, done = time.perf_counter(), 0  # real-time schedule since the last (re)start
        last_draw, wait = 0.0, 0.0
        while not self._stop.is_set():
            now = time.perf_counter()
            with self.game.lock, self._pause_on_error():
                if self.clock.paused or not self.game.running():
                    self.game.waiting(now)
                    start, done = time.perf_counter(), 0  # a new round starts on time
                else:
                    start, done = self._catch_up(now, start, done)
                self.game.housekeep()
                if now - last_draw >= 1.0 / DRAW_HZ:
                    self.game.draw(now)
                    last_draw = now
                wait = start + (done + 1) / (TICK_RATE * self.clock.speed) - time.perf_counter()
            time.sleep(min(max(wait, 0.0005), 0.01))

    def _catch_up(self, now: float, start: float, done: int) -> tuple[float, int]:
        """Step the ticks due by now; returns the (possibly restarted) schedule."""
        rate = TICK_RATE * self.clock.speed
        due = int((now - start) * rate)
        if due - done > MAX_CATCH_UP:  # fell far behind: restart the schedule
            start, done, due = now, 0, 1
        while done < due and self.game.running():
            self.clock.record_lag((now - (start + done / rate)) * 1e3)
            self.game.tick()
            done += 1
        return start, done

    @contextlib.contextmanager
    def _pause_on_error(self):
        try:
            yield
        except Exception as exc:  # noqa: BLE001 - any failure must keep the loop alive
            self.clock.paused = True
            self.error = f"{type(exc).__name__}: {exc}"
