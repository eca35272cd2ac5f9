"""What players can see each tick: line of sight and field of view between enemies."""

from __future__ import annotations

import numpy as np

from simulator.api import Observation
from simulator.constants import EYE_CROUCHED, EYE_STANDING
from simulator.map import Map

FOV_HALF_DEG = 53.0  # CS:GO's 106° horizontal field of view on a 16:9 screen


def eyes(obs: Observation) -> np.ndarray:
    height = np.where(obs.crouching, EYE_CROUCHED, EYE_STANDING)
    return obs.position + np.column_stack([np.zeros((len(height), 2)), height])


def enemy_sight(world: Map, obs: Observation) -> tuple[np.ndarray, np.ndarray]:
    """(los, seen): los[i, j] when alive enemies i and j have a clear line between eyes;
    seen[i, j] when in addition j is inside i's field of view."""
    n = len(obs.names)
    alive_t = obs.alive & (np.array(obs.team) == "T")
    alive_ct = obs.alive & (np.array(obs.team) == "CT")
    i, j = np.nonzero(alive_ct[:, None] & alive_t[None, :])
    los = np.zeros((n, n), dtype=bool)
    e = eyes(obs)
    if len(i):
        clear = world.line_of_sight(e[i], e[j])
        los[i, j] = clear
        los[j, i] = clear
    to = e[None, :, :2] - e[:, None, :2]
    bearing = np.degrees(np.arctan2(to[..., 1], to[..., 0]))
    off = np.abs((bearing - obs.yaw[:, None] + 180.0) % 360.0 - 180.0)
    return los, los & (off <= FOV_HALF_DEG)
