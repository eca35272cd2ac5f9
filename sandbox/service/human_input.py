"""A human player's held keys and mouse, as sent by the page, turned into one command a tick.

Messages (JSON, ≥ 60 per second while a key is held or the mouse moves):
    {"seq": 12, "keys": ["w", "shift"], "fire": false, "dyaw": -1.5, "dpitch": 0.2}
keys are the held ones among w a s d shift ctrl space e r; dyaw/dpitch are the mouse's view
change in degrees since the previous message (yaw counter-clockwise, pitch down), applied once.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from simulator.api import Command

KEYS = ("w", "a", "s", "d", "shift", "ctrl", "space", "e", "r")
MAX_TURN = 180.0  # degrees per message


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
    def parse(cls, message: dict) -> HeldKeys:
        if not isinstance(message, dict):
            raise InputError("a control message is a JSON object")
        unknown = set(message) - {"seq", "keys", "fire", "dyaw", "dpitch", "sent"}
        if unknown:
            raise InputError(
                f"unknown field(s) {sorted(unknown)}; allowed: seq, keys, fire, dyaw, dpitch, sent"
            )
        keys = message.get("keys", [])
        if not isinstance(keys, list) or not set(keys) <= set(KEYS):
            raise InputError(f"keys must be a list of {', '.join(KEYS)}; got {keys!r}")
        turn = [message.get("dyaw", 0.0), message.get("dpitch", 0.0)]
        for name, v in zip(("dyaw", "dpitch"), turn, strict=True):
            if not isinstance(v, int | float) or not math.isfinite(v) or abs(v) > MAX_TURN:
                raise InputError(f"{name} must be a number of degrees in ±{MAX_TURN}; got {v!r}")
        seq = message.get("seq", -1)
        if not isinstance(seq, int):
            raise InputError(f"seq must be an integer; got {seq!r}")
        return cls(
            frozenset(keys), bool(message.get("fire", False)), float(turn[0]), float(turn[1]), seq
        )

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
