"""Human takeover: players a person plays through the control websocket, their held keys, and
the movement source each goes back to when the person stops (1 s without input)."""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field

from simulator.api import Observation

from .errors import SessionError
from .human_input import HeldKeys

HUMAN_TIMEOUT = 1.0  # s without input before a human player reverts to its agent


class ControllerBusy(SessionError):
    """A second control connection for a player that one already plays."""


@dataclass
class Human:
    keys: HeldKeys = field(default_factory=HeldKeys)
    previous: str = "rulemove"
    last_input: float = field(default_factory=time.monotonic)
    connected: bool = True
    socket: bool = False  # a control websocket plays it (at most one at a time)
    applied_seq: int = -1  # the latest input sequence number applied in a tick
    applied_at: float = 0.0
    pending: HeldKeys | None = None  # posted, not yet applied (coalesced: bounded)
    on_applied: Callable[[], None] | None = None  # called by the tick that applies new input
    _posting: threading.Lock = field(default_factory=threading.Lock, repr=False)

    def post(self, keys: HeldKeys) -> None:
        """New input from the control socket's thread, without the session's lock (so the
        socket never waits for a tick): the next tick applies it. Posts merge as the held keys
        do, so a paused session holds one pending update, not every message."""
        with self._posting:
            if self.pending is None:
                self.pending = HeldKeys()
            self.pending.update(keys)
        self.last_input = time.monotonic()

    def take_inbox(self) -> None:
        """Apply what was posted (the tick does, holding the session's lock)."""
        with self._posting:
            pending, self.pending = self.pending, None
        if pending is not None:
            self.keys.update(pending)


class Takeover:
    """switch(name, source) gives a player another movement source (the session rebuilds its
    agents); the caller holds the session's lock."""

    def __init__(self, switch: Callable[[str, str], None]):
        self.humans: dict[str, Human] = {}
        self._switch = switch

    def take(self, name: str, source: str, socket: bool = False) -> Human:
        """Hand the player to a person (source: what it moved by until now); `socket`: for a
        control websocket, refused while another one plays the player."""
        human = self.humans.get(name)
        if human is not None and socket and human.socket and human.connected:
            raise ControllerBusy(f"{name} is already played from another control connection")
        if human is None:
            human = self.humans[name] = Human(previous=source)
            self._switch(name, "human")
        human.connected, human.last_input = True, time.monotonic()
        human.socket = human.socket or socket
        return human

    def release(self, name: str) -> None:
        human = self.humans.pop(name, None)
        if human is not None:
            self._switch(name, human.previous)

    def forget(self, names) -> None:
        """Stop playing these players without switching them back (they got a new source or
        left the round)."""
        for name in names:
            self.humans.pop(name, None)

    def expire(self) -> None:
        now = time.monotonic()
        for name, human in list(self.humans.items()):
            if not human.connected or now - human.last_input > HUMAN_TIMEOUT:
                self.release(name)

    def apply(self, obs: Observation, agents) -> None:
        """This tick's keys for each connected human whose player lives."""
        for name, human in self.humans.items():
            human.take_inbox()
            if human.connected and obs.alive[obs.slot(name)]:
                agents.set_human_command(name, human.keys.command())
                if human.keys.seq != human.applied_seq:
                    human.applied_seq, human.applied_at = human.keys.seq, time.monotonic()
                    if human.on_applied is not None:
                        human.on_applied()
