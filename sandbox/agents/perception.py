"""What players see each tick: enemies in their field of view with a clear line of sight."""

from __future__ import annotations

import numpy as np

from simulator.api import Observation
from simulator.map import Map
from simulator.sight import enemy_visibility


def enemy_sight(world: Map, obs: Observation) -> np.ndarray:
    """(10, 10) bool: seen[i, j] when player i sees enemy j this tick."""
    los, fov = enemy_visibility(
        world,
        obs.position[None],
        obs.crouching[None],
        obs.yaw[None],
        obs.alive[None],
        obs.is_t[None],
        only_in_view=True,
    )
    return los[0] & fov[0]
