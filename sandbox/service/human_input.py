"""A human player's held keys and mouse, as sent by the page, turned into one command a tick.

Messages (JSON, ≥ 60 per second while a key is held or the mouse moves):
    {"seq": 12, "keys": ["w", "shift"], "fire": false, "dyaw": -1.5, "dpitch": 0.2}
keys are the held ones among w a s d shift ctrl space e r; dyaw/dpitch are the mouse's view
change in degrees since the previous message (yaw counter-clockwise, pitch down), applied once.
"""

from __future__ import annotations

import json
import time
from dataclasses import dataclass, field

from simulator.api import Command

KEYS = ("w", "a", "s", "d", "shift", "ctrl", "space", "e", "r")
MAX_TURN = 180.0  # degrees per message
MAX_MESSAGE = 4096  # characters of one control message
APPLY_RATE = 240.0  # held-key updates a socket may hand the session per second (the page: ~60)


class InputError(ValueError):
    """A malformed control message; names the field and what is allowed."""


@dataclass
class HeldKeys:
    keys: frozenset = field(default_factory=frozenset)
    fire: bool = False
    dyaw: float = 0.0  # accumulated until the next tick consumes it
    dpitch: float = 0.0
    seq: int = -1

    @classmethod
    def decode(cls, text: str) -> HeldKeys:
        """From one websocket text frame; anything malformed is an InputError."""
        if len(text) > MAX_MESSAGE:
            raise InputError(f"a control message is at most {MAX_MESSAGE} characters")
        try:
            message = json.loads(text)
        except (ValueError, RecursionError) as exc:  # bad JSON, 4300+ digit numbers, nesting
            raise InputError(f"a control message is JSON: {str(exc)[:80]}") from None
        return cls.parse(message)

    @classmethod
    def parse(cls, message: dict) -> HeldKeys:
        if not isinstance(message, dict):
            raise InputError("a control message is a JSON object")
        unknown = set(message) - {"seq", "keys", "fire", "dyaw", "dpitch", "sent"}
        if unknown:
            raise InputError(
                f"unknown field(s) {sorted(unknown)}; allowed: seq, keys, fire, dyaw, dpitch, sent"
            )
        keys = message.get("keys", [])
        if not isinstance(keys, list) or not all(isinstance(k, str) and k in KEYS for k in keys):
            raise InputError(f"keys must be a list of {', '.join(KEYS)}; got {_short(keys)}")
        turn = [message.get("dyaw", 0.0), message.get("dpitch", 0.0)]
        for name, v in zip(("dyaw", "dpitch"), turn, strict=True):
            if not isinstance(v, int | float) or not -MAX_TURN <= v <= MAX_TURN:  # NaN fails
                raise InputError(
                    f"{name} must be a number of degrees in ±{MAX_TURN}; got {_short(v)}"
                )
        seq, fire = message.get("seq", -1), message.get("fire", False)
        if not isinstance(seq, int):
            raise InputError(f"seq must be an integer; got {_short(seq)}")
        if not isinstance(fire, bool):
            raise InputError(f"fire must be true or false; got {_short(fire)}")
        return cls(frozenset(keys), fire, float(turn[0]), float(turn[1]), seq)

    def update(self, new: HeldKeys) -> None:
        """Take the new held state; mouse turns add up until a tick applies them."""
        self.keys, self.fire, self.seq = new.keys, new.fire, new.seq
        self.dyaw += new.dyaw
        self.dpitch += new.dpitch

    def command(self) -> Command:
        """This tick's command (consumes the accumulated mouse turn)."""
        k = self.keys
        cmd = Command(
            forward=float(("w" in k) - ("s" in k)),
            side=float(("d" in k) - ("a" in k)),
            walk="shift" in k,
            crouch="ctrl" in k,
            jump="space" in k,
            fire=self.fire,
            reload="r" in k,
            use="e" in k,
            yaw_delta=self.dyaw,
            pitch_delta=self.dpitch,
        )
        self.dyaw = self.dpitch = 0.0
        return cmd


def _short(value) -> str:
    """A value as an error message quotes it: never more than 40 characters."""
    text = repr(value)
    return text if len(text) <= 40 else text[:37] + "..."


class Throttle:
    """Coalesces a socket's control messages so that it hands the session (and takes its lock)
    at most APPLY_RATE times a second: held keys are replaced and mouse turns add up, so a
    flood loses nothing and cannot delay the ticks."""

    def __init__(self, rate: float = APPLY_RATE):
        self.interval, self.pending, self.last = 1.0 / rate, None, -float("inf")

    def add(self, keys: HeldKeys) -> None:
        if self.pending is None:
            self.pending = HeldKeys()
        self.pending.update(keys)

    def wait_s(self, longest: float) -> float:
        """Seconds until a pending update is due (at most `longest`)."""
        if self.pending is None:
            return longest
        return min(max(self.last + self.interval - time.monotonic(), 0.0), longest)

    def due(self) -> HeldKeys | None:
        """The coalesced update when one is pending and the interval has passed."""
        now = time.monotonic()
        if self.pending is None or now - self.last < self.interval:
            return None
        keys, self.pending, self.last = self.pending, None, now
        return keys
