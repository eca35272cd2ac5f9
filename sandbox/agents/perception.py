"""What players can see each tick: enemies in the field of view with a clear line of sight."""

from __future__ import annotations

import math

import numba
import numpy as np

from simulator.api import Observation
from simulator.constants import EYE_CROUCHED, EYE_STANDING
from simulator.map import Map
from simulator.map._sight import ray_clear

FOV_HALF_DEG = 53.0  # CS:GO's 106° horizontal field of view on a 16:9 screen


@numba.njit(cache=True)
def _sight(pos, crouching, yaw, alive, is_t, sight):
    """seen[i, j]: alive enemies, j within i's field of view, clear line between the eyes.
    Rays are traced only for pairs where at least one sees the other's bearing."""
    n = pos.shape[0]
    seen = np.zeros((n, n), dtype=np.bool_)
    eye = pos.copy()
    for i in range(n):
        eye[i, 2] += EYE_CROUCHED if crouching[i] else EYE_STANDING
    for i in range(n):
        for j in range(n):
            if i >= j or not alive[i] or not alive[j] or is_t[i] == is_t[j]:
                continue
            bearing = math.degrees(math.atan2(eye[j, 1] - eye[i, 1], eye[j, 0] - eye[i, 0]))
            i_sees = abs((bearing - yaw[i] + 180.0) % 360.0 - 180.0) <= FOV_HALF_DEG
            j_sees = abs((bearing + 180.0 - yaw[j] + 180.0) % 360.0 - 180.0) <= FOV_HALF_DEG
            if (i_sees or j_sees) and ray_clear(eye[i], eye[j], *sight):
                seen[i, j] = i_sees
                seen[j, i] = j_sees
    return seen


def enemy_sight(world: Map, obs: Observation) -> np.ndarray:
    """(10, 10) bool: seen[i, j] when player i sees enemy j this tick."""
    is_t = np.array([t == "T" for t in obs.team])
    return _sight(
        obs.position, obs.crouching, obs.yaw, obs.alive, is_t, world.sight_grid.kernel_args()
    )
