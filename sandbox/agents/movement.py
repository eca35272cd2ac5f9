"""The 97 movement classes (SPEC.md §4) and the MovementPolicy interface."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol

import numpy as np

N_CLASSES = 97
N_DIRECTIONS = 16
RUN, WALK, CROUCH = 0, 1, 2
STAND_STILL = 0


@dataclass(frozen=True)
class MoveClass:
    moving: bool
    direction: int = 0  # 0..15, 22.5° steps counter-clockwise from +x (world frame)
    stature: int = RUN  # RUN, WALK or CROUCH
    jump: bool = False

    @property
    def angle(self) -> float:
        return math.radians(22.5 * self.direction)


def encode(direction: int, stature: int = RUN, jump: bool = False) -> int:
    return 1 + int(jump) * 48 + direction * 3 + stature


def _decode(cls: int) -> MoveClass:
    if cls == STAND_STILL:
        return MoveClass(False)
    jump, rest = divmod(cls - 1, 48)
    direction, stature = divmod(rest, 3)
    return MoveClass(True, direction, stature, bool(jump))


_DECODED = tuple(_decode(c) for c in range(N_CLASSES))


def decode(cls: int) -> MoveClass:
    if not 0 <= cls < N_CLASSES:
        raise ValueError(f"movement class {cls} out of range 0..{N_CLASSES - 1}")
    return _DECODED[cls]


def direction_bin(dx: float, dy: float) -> int:
    """SPEC §4's bin of a world-frame direction."""
    return int(((math.degrees(math.atan2(dy, dx)) % 360.0) + 11.25) / 22.5) % N_DIRECTIONS


def keys_for(cls: int, yaw_deg: float) -> tuple[float, float, bool, bool, bool]:
    """(forward, side, walk, crouch, jump) that move in the class's world direction while
    looking along yaw: forward/side are the direction's components in the view frame (side > 0
    is right), exact for every direction, as bots may press fractional keys."""
    move = decode(cls)
    if not move.moving:
        return 0.0, 0.0, False, False, False
    rel = move.angle - math.radians(yaw_deg)
    return (math.cos(rel), -math.sin(rel), move.stature == WALK, move.stature == CROUCH, move.jump)


def one_hot(cls: int) -> np.ndarray:
    dist = np.zeros(N_CLASSES)
    dist[cls] = 1.0
    return dist


class MovementPolicy(Protocol):
    """A movement source: given one team's view of the game, a 97-way distribution for each
    of its players it controls; queried every 125 ms (16 ticks)."""

    def query(self, view) -> dict[str, np.ndarray]: ...

    def reset(self) -> None: ...
