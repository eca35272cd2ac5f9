"""Floor planes of the nav areas.

awpy gives each area's floor height at only two corners, north-west (min x, min y) and
south-east (max x, max y). A ramp or staircase rises along one axis, so interpolating along
the diagonal puts the middle of a stair's lower edge half a flight too high (enough to make
it a wall). Each sloped area's rise axis is inferred instead: of "along x", "along y" and
"diagonal", the one whose heights at the edges it shares with its neighbours best match theirs.
"""

from __future__ import annotations

import numpy as np

from ._asset import NavData

FLAT = 1.0  # areas whose corners differ less than this are flat


def floor_planes(nav: NavData) -> np.ndarray:
    """(n, 3) coefficients (c0, cu, cv): floor z = c0 + cu·u + cv·v with u, v in 0..1 across
    the box from its north-west corner."""
    nw, se = nav.corner_z[:, 0], nav.corner_z[:, 1]
    rise = se - nw
    models = np.stack(
        [
            np.column_stack([nw, rise, 0 * rise]),  # along x
            np.column_stack([nw, 0 * rise, rise]),  # along y
            np.column_stack([nw, rise / 2, rise / 2]),
        ]
    )  # diagonal
    planes = models[2].copy()
    sloped = np.flatnonzero(np.abs(rise) >= FLAT)
    edges = _shared_edges(nav)
    for _ in range(2):  # a second pass lets neighbours' choices inform each other
        chosen = planes.copy()
        for a in sloped:
            errors = [_edge_error(nav, models[m][a], a, edges.get(a, []), planes) for m in range(3)]
            chosen[a] = models[int(np.argmin(errors))][a]
        planes = chosen
    return planes


def plane_z(nav: NavData, plane: np.ndarray, a: int, xy: np.ndarray) -> np.ndarray:
    size = np.maximum(nav.box_max[a] - nav.box_min[a], 1e-6)
    uv = np.clip((xy - nav.box_min[a]) / size, 0.0, 1.0)
    return plane[0] + plane[1] * uv[..., 0] + plane[2] * uv[..., 1]


def _edge_error(nav, plane, a, neighbours, planes) -> float:
    if not neighbours:
        return 0.0
    error = 0.0
    for b, points in neighbours:
        error += np.abs(plane_z(nav, plane, a, points) - plane_z(nav, planes[b], b, points)).sum()
    return error


def _shared_edges(nav: NavData) -> dict[int, list[tuple[int, np.ndarray]]]:
    """For each area, its connected neighbours and three sample points on each shared edge."""
    out: dict[int, list[tuple[int, np.ndarray]]] = {}
    lo, hi = nav.box_min, nav.box_max
    for a, b in nav.connections:
        top, bottom = np.maximum(lo[a], lo[b]), np.minimum(hi[a], hi[b])
        if np.any(top > bottom + 1.0):
            continue  # not touching
        points = top + (bottom - top) * np.array([[0.1], [0.5], [0.9]])
        out.setdefault(int(a), []).append((int(b), points))
    return out
