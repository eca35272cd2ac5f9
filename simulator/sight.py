"""Who can see whom: line of sight between players' eyes and fields of view, batched over
states (live agents pass one state; dataset curation passes every sample of a round)."""

from __future__ import annotations

import math

import numba
import numpy as np

from simulator.map import Map
from simulator.map._sight import ray_clear

from .constants import EYE_CROUCHED, EYE_STANDING

FOV_HALF_DEG = 53.0  # CS:GO's 106° horizontal field of view on a 16:9 screen


@numba.njit(cache=True)
def _visibility(pos, crouching, yaw, alive, is_t, sight, only_in_view):
    s_n, n = pos.shape[0], pos.shape[1]
    los = np.zeros((s_n, n, n), dtype=np.bool_)
    fov = np.zeros((s_n, n, n), dtype=np.bool_)
    eye_i, eye_j = np.empty(3), np.empty(3)
    for s in range(s_n):
        for i in range(n):
            for j in range(i + 1, n):
                if not alive[s, i] or not alive[s, j] or is_t[s, i] == is_t[s, j]:
                    continue
                for k in range(3):
                    eye_i[k], eye_j[k] = pos[s, i, k], pos[s, j, k]
                eye_i[2] += EYE_CROUCHED if crouching[s, i] else EYE_STANDING
                eye_j[2] += EYE_CROUCHED if crouching[s, j] else EYE_STANDING
                bearing = math.degrees(math.atan2(eye_j[1] - eye_i[1], eye_j[0] - eye_i[0]))
                i_sees = abs((bearing - yaw[s, i] + 180.0) % 360.0 - 180.0) <= FOV_HALF_DEG
                j_sees = abs((bearing - yaw[s, j]) % 360.0 - 180.0) <= FOV_HALF_DEG
                fov[s, i, j], fov[s, j, i] = i_sees, j_sees
                if only_in_view and not (i_sees or j_sees):
                    continue
                clear = ray_clear(eye_i, eye_j, *sight)
                los[s, i, j], los[s, j, i] = clear, clear
    return los, fov


def enemy_visibility(
    world: Map, pos, crouching, yaw, alive, is_t, only_in_view: bool = False
) -> tuple[np.ndarray, np.ndarray]:
    """For (S, 10, ...) states: los[s, i, j] when living enemies i and j have a clear line
    between their eyes; fov[s, i, j] when j lies inside i's horizontal field of view. With
    only_in_view, rays are traced only for pairs where one is in the other's view."""
    return _visibility(
        np.ascontiguousarray(pos, dtype=np.float64),
        crouching,
        yaw,
        alive,
        is_t,
        world.sight_grid.kernel_args(),
        only_in_view,
    )
