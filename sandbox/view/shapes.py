"""Geometry for the view, in world units: the player figure (a box with a nose that shows where
the player faces), crosses, area diagonals and outlines, view rays."""

from __future__ import annotations

import numpy as np

from simulator.api import Observation
from simulator.map import Map

# the figure: a unit pentagon (a square with a nose towards +x) extruded over z in [-0.5, 0.5]
_OUTLINE = np.array([[0.6, 0.0], [0.1, 0.5], [-0.5, 0.5], [-0.5, -0.5], [0.1, -0.5]])
FIGURE_VERTICES = np.array([[x, y, z] for z in (-0.5, 0.5) for x, y in _OUTLINE], dtype=np.float32)
_N = len(_OUTLINE)
FIGURE_FACES = np.array(
    [[0, k + 1, k] for k in range(1, _N - 1)]  # bottom (fan, seen from below)
    + [[_N, _N + k, _N + k + 1] for k in range(1, _N - 1)]  # top
    + [f for k in range(_N) for f in (
        [k, (k + 1) % _N, _N + (k + 1) % _N], [k, _N + (k + 1) % _N, _N + k]
    )],  # sides
    dtype=np.uint32,
)  # fmt: skip
RAY_LENGTH = 160.0
LIFT = 6.0  # overlays float this far above the floor, over the figures' feet


def cross(at: np.ndarray, size: float) -> np.ndarray:
    """(2, 2, 3) segments of an X centred on a point."""
    d = size / 2
    return np.array(
        [[at + [-d, -d, 0], at + [d, d, 0]], [at + [-d, d, 0], at + [d, -d, 0]]], dtype=float
    )


def box_diagonals(world: Map, areas: np.ndarray, outline: bool = False) -> np.ndarray:
    """(k, 2, 3) one diagonal per area from its north-west to its south-east corner at floor
    height (the dissertation's "probability lines"), or with outline the 4 edges of each."""
    areas = np.asarray(areas, dtype=np.int64)
    lo, hi = world.nav.box_min[areas], world.nav.box_max[areas]
    z = world.nav.corner_z[areas] + LIFT
    nw = np.column_stack([lo, z[:, 0]])
    se = np.column_stack([hi, z[:, 1]])
    if not outline:
        return np.stack([nw, se], axis=1)
    ne = np.column_stack([hi[:, 0], lo[:, 1], z.mean(axis=1)])
    sw = np.column_stack([lo[:, 0], hi[:, 1], z.mean(axis=1)])
    edges = [(nw, ne), (ne, se), (se, sw), (sw, nw)]
    return np.concatenate([np.stack(e, axis=1) for e in edges])


def ray_segments(obs: Observation, alive: np.ndarray) -> np.ndarray:
    """(10, 2, 3) each living player's view ray from the eye; dead players' rays are empty."""
    eye = obs.position + [0.0, 0.0, 64.0]
    yaw, pitch = np.radians(obs.yaw), np.radians(obs.pitch)
    view = np.stack([np.cos(pitch) * np.cos(yaw), np.cos(pitch) * np.sin(yaw), -np.sin(pitch)], -1)
    end = eye + view * RAY_LENGTH * alive[:, None]
    return np.stack([eye, end], axis=1)


def yaw_quaternions(yaw_degrees: np.ndarray) -> np.ndarray:
    """(n, 4) wxyz rotations about +z by each yaw (0 = +x, counter-clockwise)."""
    half = np.radians(np.asarray(yaw_degrees, dtype=float)) / 2
    zero = np.zeros_like(half)
    return np.stack([np.cos(half), zero, zero, np.sin(half)], axis=-1)
