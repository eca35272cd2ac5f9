"""Walking along the nav graph: waypoints as area sets, cached A* paths, portal targets."""

from __future__ import annotations

import math

import numpy as np

from model.movement import CROUCH, RUN, STAND_STILL, direction_bin, encode
from simulator.map import Map

ARRIVE = 24.0  # units from a target point that count as there
STUCK_SPEED = 10.0  # u/s: commanded to move but this slow -> an obstacle: jump + crouch


def waypoint_areas(world: Map, spec) -> np.ndarray:
    """A waypoint given as a place name or a tuple of nav area ids -> area indices."""
    if isinstance(spec, str):
        return world.areas_of_place(spec)
    return world.index_of(list(spec))


class PathFollower:
    """Follows an A* path of areas to a target point; replans when the player leaves it."""

    def __init__(self, world: Map):
        self.world = world
        self.goal_area = -1
        self.goal = None
        self.path: list[int] = []

    def set_goal(self, point: np.ndarray) -> None:
        area = int(self.world.nearest_area(point + [0.0, 0.0, 1.0])[0])
        if area != self.goal_area or self.goal is None:
            self.path = []
        self.goal_area, self.goal = area, np.asarray(point, dtype=np.float64)

    def next_point(self, position: np.ndarray, area: int) -> np.ndarray | None:
        """Where to head now, or None when arrived."""
        if self.goal is None:
            return None
        if np.linalg.norm(self.goal[:2] - position[:2]) <= ARRIVE:
            return None
        if area < 0 or area == self.goal_area:
            return self.goal
        if area not in self.path:
            try:
                self.path = self.world.path(area, self.goal_area)
            except ValueError:
                return self.goal
        k = self.path.index(area)
        if k + 1 >= len(self.path):
            return self.goal
        return self._portal(area, self.path[k + 1])

    def _portal(self, a: int, b: int) -> np.ndarray:
        return self.world.portals([a], [b])[0]


def move_toward(position, target, speed: float, was_moving: bool, stature: int = RUN) -> int:
    """The movement class heading from position to target (stand still when target is None);
    the SPEC §6 jump heuristic when the last move stalled against an obstacle."""
    if target is None:
        return STAND_STILL
    d = np.asarray(target) - np.asarray(position)
    if math.hypot(d[0], d[1]) < 1e-6:
        return STAND_STILL
    direction = direction_bin(d[0], d[1])
    if was_moving and speed < STUCK_SPEED:
        return encode(direction, CROUCH, jump=True)
    return encode(direction, stature)
