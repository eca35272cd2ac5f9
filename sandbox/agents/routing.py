"""Walking along the nav graph: waypoints as area sets, cached A* paths, portal targets."""

from __future__ import annotations

import math
from collections import deque

import numpy as np

from model.movement import CROUCH, RUN, STAND_STILL, decode, direction_bin, encode
from simulator.map import Map

ARRIVE = 24.0  # units from a target point that count as there
NEAR = 48.0  # units from a target point where a stalled player takes it as reached
STUCK_SPEED = 10.0  # u/s: commanded to move but this slow -> an obstacle: jump + crouch
STALL_DECISIONS = 16  # calls (decisions, 2 s) without headway: the way ahead is blocked
STALL_PROGRESS = 32.0  # net units over those calls that count as headway (a walk is 250+)
DETOUR = 400.0  # units a way round a blocked area may add to the walk


def waypoint_areas(world: Map, spec) -> np.ndarray:
    """A waypoint given as a place name or a tuple of nav area ids -> area indices."""
    if isinstance(spec, str):
        return world.areas_of_place(spec)
    return world.index_of(list(spec))


class PathFollower:
    """Follows an A* path of areas to a target point; replans when the player leaves it.

    A player can stall where the nav mesh says it may walk (a connection its hull does not fit
    through, a ledge too high to jump) or stand in one of the areas with no nav connection.
    After STALL_DECISIONS calls in a row without STALL_PROGRESS of headway the follower
    avoids the area ahead where a way round adds at most DETOUR, or, within NEAR of the goal,
    takes it as reached (until the goal changes); off the graph it walks into a connected
    area beside it. A goal in an unconnected area is walked to through the connected area
    nearest it."""

    def __init__(self, world: Map):
        self.world = world
        self.goal_area = -1
        self.goal = None
        self.path: list[int] = []
        self.blocked = np.zeros(world.n_areas, dtype=bool)  # areas this walk could not enter
        self.reached = False
        self._entry: int | None = None  # the connected area an off-graph walk steps into
        self._trail: deque[np.ndarray] = deque(maxlen=STALL_DECISIONS + 1)  # positions per call

    def set_goal(self, point: np.ndarray) -> None:
        point = np.asarray(point, dtype=np.float64)
        area = int(self.world.nearest_area(point + [0.0, 0.0, 1.0])[0])
        if not self.world.connected[area]:  # walk to the connected area beside it
            area = self._nearest(self.world.walk_starts(point), point)
        if area != self.goal_area or self.goal is None:
            self.path, self.reached, self._entry = [], False, None
            self.blocked[:] = False
            self._trail.clear()
        self.goal_area, self.goal = area, point

    def next_point(self, position: np.ndarray, area: int, moving: bool = True) -> np.ndarray | None:
        """Where to head now, or None when arrived. moving: whether the player's last move
        was one (a player standing by choice shows no stall)."""
        if self.goal is None or self.reached:
            return None
        to_goal = np.linalg.norm(self.goal[:2] - position[:2])
        if to_goal <= ARRIVE:
            return None
        stalled = self._stalled(position, moving)
        if stalled and to_goal <= NEAR:
            self.reached = True  # as near as it gets (a centre within a wall's reach)
            return None
        if area < 0:
            return self.goal
        if not self.world.connected[area]:
            return self._off_graph(position, stalled)
        ahead = None if area == self.goal_area else self._ahead(area)
        if stalled and ahead not in (None, self.goal_area):
            ahead = self._detour(area, ahead)
        return self.goal if ahead is None else self.world.portal(area, ahead)

    def _stalled(self, position: np.ndarray, moving: bool) -> bool:
        """Whether the last STALL_DECISIONS calls, each after a move, made under
        STALL_PROGRESS of net headway (jumps at a wall jitter in place); the count then
        restarts."""
        if not moving:
            self._trail.clear()
            return False
        self._trail.append(np.array(position[:2], dtype=np.float64))
        if len(self._trail) <= STALL_DECISIONS:
            return False
        if np.linalg.norm(self._trail[-1] - self._trail[0]) >= STALL_PROGRESS:
            return False
        self._trail.clear()
        return True

    def _detour(self, area: int, ahead: int) -> int:
        """Avoid the area ahead where a path round it is at most DETOUR longer; else keep
        the path (and the jump heuristic): a long way round, picked at a door a teammate
        jams, walked CTs across the map."""
        path, world = self.path, self.world
        self.blocked[ahead], self.path = True, []
        around = self._ahead(area)
        if (
            around is not None
            and self._length(self.path) <= world.geodesic[area, self.goal_area] + DETOUR
        ):
            return around
        self.blocked[ahead], self.path = False, path
        return ahead

    def _length(self, path: list[int]) -> float:
        """Walking length of a path of areas, centre to centre."""
        centres = self.world.centres[path]
        return float(np.linalg.norm(np.diff(centres, axis=0), axis=1).sum())

    def _ahead(self, area: int) -> int | None:
        """The next area on a path from area to the goal's avoiding the blocked ones (those
        forgotten when they leave no path); None where there is no path."""
        if area not in self.path:
            try:
                self.path = self.world.path(area, self.goal_area, self.blocked)
            except ValueError:
                if not self.blocked.any():
                    return None
                self.blocked[:] = False
                return self._ahead(area)
        k = self.path.index(area)
        return self.path[k + 1] if k + 1 < len(self.path) else None

    def _off_graph(self, position: np.ndarray, stalled: bool) -> np.ndarray:
        """From an area with no nav connection: into the connected area beside it (Map.
        walk_starts) with the shortest walk on, then along the path from there."""
        world = self.world
        if stalled and self._entry is not None:
            self.blocked[self._entry] = True
        starts = world.walk_starts(position)
        starts = starts[world.connected[starts] & ~self.blocked[starts]]
        if not len(starts):  # every way off is blocked: try them all again
            self.blocked[:] = False
            return self.goal
        legs = np.linalg.norm(world.centres[starts] - position, axis=1)
        self._entry = entry = starts[int(np.argmin(legs + world.geodesic[starts, self.goal_area]))]
        lo, hi = world.nav.box_min[entry, :2], world.nav.box_max[entry, :2]
        inset = np.minimum(8.0, (hi - lo) / 2)
        inside = np.clip(position[:2], lo + inset, hi - inset)
        if np.linalg.norm(inside - position[:2]) > ARRIVE:  # step into it first
            return np.r_[inside, world.centres[entry, 2]]
        ahead = None if entry == self.goal_area else self._ahead(entry)
        return self.goal if ahead is None else self.world.portal(entry, ahead)

    def _nearest(self, areas: np.ndarray, point: np.ndarray) -> int:
        return int(areas[np.argmin(np.linalg.norm(self.world.centres[areas] - point, axis=1))])


def was_moving(view, name: str) -> bool:
    """Whether the player's current movement class (TeamView.moves) moves."""
    return decode(view.moves.get(name, STAND_STILL)).moving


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
