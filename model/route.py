"""The way to the bomb (ModelConfig.route): the ground-plane direction in which each player's
shortest walk to the bomb heads next.

The bomb features (features.py) give the straight line to the bomb. The demonstrator walks
the nav mesh's shortest route, and where a box or a wall stands between a CT and the bomb the
two part: within 40-150 units of the bomb after the last T died they differ by more than 45°
for 22% of the demonstrator's samples and 35% of a student's, which circles the obstacle
(MODEL_CARD, session 41). This is the route's next point as the demonstrator's path follower
(sandbox.agents.routing) heads for it: the bomb inside the bomb's area, else the portal into
the next area of the geodesic walk.
"""

from __future__ import annotations

import numpy as np

from model.features import RAW_NAMES
from simulator.map import Map

ROUTE_WIDTH = 2
_IDX_ALIVE = RAW_NAMES.index("alive")


def route_inputs(world: Map, raw: np.ndarray) -> np.ndarray:
    """(..., 10, N_RAW) raw tokens → (..., 10, ROUTE_WIDTH) float32: the unit (x, y) direction
    from each living player to the next point of its walk to the bomb (0 for the dead, for a
    player on the bomb and where the bomb is out of reach)."""
    pos = raw[..., :3].reshape(-1, 3).astype(np.float64)
    bomb = raw[..., -3:].reshape(-1, 3).astype(np.float64)
    out = np.zeros((len(pos), ROUTE_WIDTH))
    live = np.flatnonzero(raw[..., _IDX_ALIVE].reshape(-1) > 0.5)
    if len(live):
        out[live] = _directions(world, pos[live], bomb[live])
    return out.reshape(*raw.shape[:-1], ROUTE_WIDTH).astype(np.float32)


def _directions(world: Map, pos: np.ndarray, bomb: np.ndarray) -> np.ndarray:
    areas, goals = _areas(world, pos), _areas(world, bomb)
    hops = world.next_hops(areas, goals)
    target = world.portals(areas, np.maximum(hops, 0))
    target = np.where((areas == goals)[:, None], bomb, target)
    ahead = np.where((hops >= 0)[:, None], target - pos, 0.0)[:, :2]
    length = np.linalg.norm(ahead, axis=1, keepdims=True)
    return np.where(length > 1.0, ahead / np.maximum(length, 1.0), 0.0)


def _areas(world: Map, points: np.ndarray) -> np.ndarray:
    """The area under each point (lifted 1 unit, as the path follower places its goal), the
    nearest one for points off the mesh (players in the air)."""
    lifted = points + [0.0, 0.0, 1.0]
    areas = world.area_at(lifted)
    off = areas < 0
    if off.any():
        areas[off] = world.nearest_area(lifted[off])
    return areas
