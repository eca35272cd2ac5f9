"""The movement vocabulary (SPEC.md §4): N_CLASSES commands, each standing still or moving in
one of 16 world directions at a stature (run, walk, crouch), with or without a jump.

Class 0 stands still; class 1 + 48·jump + 3·direction + stature moves. Labels, the network,
the agents, the viewer and the data statistics all read it from here.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

N_DIRECTIONS = 16
N_STATURES = 3
RUN, WALK, CROUCH = range(N_STATURES)
STAND_STILL = 0
N_CLASSES = 1 + 2 * N_DIRECTIONS * N_STATURES  # = 97
_PER_JUMP = N_DIRECTIONS * N_STATURES


@dataclass(frozen=True)
class MoveClass:
    moving: bool
    direction: int = 0  # 0..15, 22.5° steps counter-clockwise from +x (world frame)
    stature: int = RUN  # RUN, WALK or CROUCH
    jump: bool = False

    @property
    def angle(self) -> float:
        return math.radians(22.5 * self.direction)


def encode(direction, stature=RUN, jump=False):
    """The class of a moving command; numbers give an int (the agents' per-player path, kept
    free of numpy overhead), arrays an array of classes (labelling)."""
    if not isinstance(direction, np.ndarray):
        return 1 + int(jump) * _PER_JUMP + direction * N_STATURES + stature
    jump = np.asarray(jump, np.int64)  # statures and jumps broadcast against the directions
    return 1 + jump * _PER_JUMP + np.asarray(direction) * N_STATURES + np.asarray(stature)


def _decode(cls: int) -> MoveClass:
    if cls == STAND_STILL:
        return MoveClass(False)
    jump, rest = divmod(cls - 1, _PER_JUMP)
    direction, stature = divmod(rest, N_STATURES)
    return MoveClass(True, direction, stature, bool(jump))


_DECODED = tuple(_decode(c) for c in range(N_CLASSES))
# (N_CLASSES, 2) unit vector of each class's world direction; zero for standing still
HEADINGS = np.array(
    [[math.cos(m.angle), math.sin(m.angle)] if m.moving else [0.0, 0.0] for m in _DECODED]
)
_COMPASS = (
    "E",
    "ENE",
    "NE",
    "NNE",
    "N",
    "NNW",
    "NW",
    "WNW",
    "W",
    "WSW",
    "SW",
    "SSW",
    "S",
    "SSE",
    "SE",
    "ESE",
)
_STATURE_NAMES = ("run", "walk", "crouch")


def describe(cls: int) -> str:
    """A class in words, for people: "stand still", "run NE", "crouch W + jump" (north is
    the map's +y)."""
    move = decode(cls)
    if not move.moving:
        return "stand still"
    words = f"{_STATURE_NAMES[move.stature]} {_COMPASS[move.direction]}"
    return words + " + jump" if move.jump else words


def decode(cls: int) -> MoveClass:
    if not 0 <= cls < N_CLASSES:
        raise ValueError(f"movement class {cls} out of range 0..{N_CLASSES - 1}")
    return _DECODED[cls]


def direction_bin(dx, dy):
    """SPEC §4's direction bin of world-frame directions: numbers give an int, arrays an
    array (the same formula either way)."""
    if not isinstance(dx, np.ndarray):
        return int(((math.degrees(math.atan2(dy, dx)) % 360.0) + 11.25) / 22.5) % N_DIRECTIONS
    angle = np.degrees(np.arctan2(dy, dx)) % 360.0
    return ((angle + 11.25) / 22.5).astype(np.int64) % N_DIRECTIONS


def keys_for(cls: int, yaw_deg: float) -> tuple[float, float, bool, bool, bool]:
    """(forward, side, walk, crouch, jump) that move in the class's world direction while
    looking along yaw: forward/side are the direction's components in the view frame (side > 0
    is right), exact for every direction, as bots may press fractional keys."""
    move = decode(cls)
    if not move.moving:
        return 0.0, 0.0, False, False, False
    rel = move.angle - math.radians(yaw_deg)
    return (math.cos(rel), -math.sin(rel), move.stature == WALK, move.stature == CROUCH, move.jump)


ONE_HOT = np.eye(N_CLASSES)


def one_hot(cls: int) -> np.ndarray:
    """A distribution that is certain of one class (a fresh array the caller may change)."""
    return ONE_HOT[cls].copy()


def softmax(logits: np.ndarray) -> np.ndarray:
    """Probabilities over the last axis of logits (class scores, or any other choice's)."""
    z = np.exp(logits - logits.max(axis=-1, keepdims=True))
    return z / z.sum(axis=-1, keepdims=True)


def statures_of(cls: int) -> np.ndarray | None:
    """The classes moving in cls's direction, with its jump, in each stature (RUN, WALK,
    CROUCH order); None for standing still."""
    move = _DECODED[cls]
    if not move.moving:
        return None
    return encode(np.full(N_STATURES, move.direction), np.arange(N_STATURES), move.jump)


def class_at(cumulative: np.ndarray, quantile: float) -> int:
    """The class at `quantile` (0..1) of a distribution given by its cumulative sums (which
    need not end at 1): how the agents draw a class, from a fresh or a held random number."""
    index = int(np.searchsorted(cumulative, quantile * cumulative[-1], side="right"))
    return min(index, N_CLASSES - 1)
