"""Point -> nav area queries, compiled with numba (called per tick for every player)."""

from __future__ import annotations

from dataclasses import dataclass

import numba
import numpy as np

from ._asset import NavData

BUCKET = 64.0  # units per side of the coarse grid that lists candidate areas
FLOOR_TOLERANCE = 18.0  # a point up to a step height below a floor still stands on it
MAX_PAD = 16.0  # the most a box is padded toward a connected neighbour across a gap


@dataclass(frozen=True)
class AreaIndex:
    """Areas bucketed on a coarse xy grid (CSR lists) for constant-time candidate lookup."""

    origin: np.ndarray  # (2,) grid origin
    shape: tuple[int, int]
    starts: np.ndarray  # (cells + 1,) int64 offsets into members
    members: np.ndarray  # area indices
    box: np.ndarray  # (n, 4) min_x, min_y, max_x, max_y
    plane: np.ndarray  # (n, 3) floor planes
    pads: np.ndarray  # (n, 4) reach past min x, min y, max x, max y toward connected areas

    def kernel_args(self) -> tuple:
        """The arguments locate_point takes after (x, y, z, tol, padded)."""
        nx, ny = self.shape
        return (self.origin, nx, ny, self.starts, self.members, self.box, self.plane, self.pads)


def build_area_index(nav: NavData, plane: np.ndarray) -> AreaIndex:
    origin = nav.box_min.min(axis=0) - BUCKET
    lo = ((nav.box_min - MAX_PAD - origin) // BUCKET).astype(np.int64)
    hi = ((nav.box_max + MAX_PAD - origin) // BUCKET).astype(np.int64)
    shape = tuple(int(v) + 2 for v in hi.max(axis=0))
    lists: list[list[int]] = [[] for _ in range(shape[0] * shape[1])]
    for a, ((x0, y0), (x1, y1)) in enumerate(zip(lo, hi, strict=True)):
        for i in range(x0, x1 + 1):
            for j in range(y0, y1 + 1):
                lists[i * shape[1] + j].append(a)
    starts = np.cumsum([0] + [len(m) for m in lists]).astype(np.int64)
    members = np.array([a for m in lists for a in m], dtype=np.int64)
    box = np.column_stack([nav.box_min, nav.box_max])
    return AreaIndex(origin, shape, starts, members, box, plane, gap_pads(nav))


def gap_pads(nav: NavData) -> np.ndarray:
    """How far each box reaches past each side toward a connected area across a gap.

    The nav generator leaves gaps of up to ~30 units between connected areas (ledges,
    drops, props), which a player's 32-unit body spans; each side of a gap reaches half way
    (+1). Sides facing walls get no pad, so walls stop players exactly where they did."""
    pads = np.zeros((len(nav.ids), 4))
    lo, hi = nav.box_min, nav.box_max
    for a, b in nav.connections:
        for axis in (0, 1):
            other = 1 - axis
            overlap = min(hi[a, other], hi[b, other]) - max(lo[a, other], lo[b, other])
            if overlap <= 0:
                continue
            for side, gap in (
                (axis, lo[a, axis] - hi[b, axis]),  # b before a
                (axis + 2, lo[b, axis] - hi[a, axis]),
            ):  # b after a
                if 0 < gap <= 2 * MAX_PAD:
                    pads[a, side] = max(pads[a, side], min(gap / 2 + 1, MAX_PAD))
                    pads[b, (side + 2) % 4] = max(
                        pads[b, (side + 2) % 4], min(gap / 2 + 1, MAX_PAD)
                    )
    return pads


@numba.njit(cache=True)
def floor_at(box: np.ndarray, plane: np.ndarray, a: int, x: float, y: float) -> float:
    """Floor z of area a at (x, y), from its floor plane (see _floors.floor_planes)."""
    w = max(box[a, 2] - box[a, 0], 1e-6)
    h = max(box[a, 3] - box[a, 1], 1e-6)
    u = min(max((x - box[a, 0]) / w, 0.0), 1.0)
    v = min(max((y - box[a, 1]) / h, 0.0), 1.0)
    return plane[a, 0] + plane[a, 1] * u + plane[a, 2] * v


@numba.njit(cache=True)
def locate_point(x, y, z, tol, padded, origin, nx, ny, starts, members, box, plane, pads):
    """(area, floor z) of the area under (x, y) whose floor is highest at or below z + tol,
    else the lowest floor above; (-1, nan) when no area covers (x, y). With `padded`, boxes
    reach across the gaps to their connected neighbours (see gap_pads); the floor continues
    flat past the edge."""
    i = int((x - origin[0]) // BUCKET)
    j = int((y - origin[1]) // BUCKET)
    if i < 0 or j < 0 or i >= nx or j >= ny:
        return -1, np.nan
    cell = i * ny + j
    below, below_z = -1, -np.inf
    above, above_z = -1, np.inf
    for k in range(starts[cell], starts[cell + 1]):
        a = members[k]
        if padded:
            outside = (
                x < box[a, 0] - pads[a, 0]
                or x > box[a, 2] + pads[a, 2]
                or y < box[a, 1] - pads[a, 1]
                or y > box[a, 3] + pads[a, 3]
            )
        else:
            outside = x < box[a, 0] or x > box[a, 2] or y < box[a, 1] or y > box[a, 3]
        if outside:
            continue
        fz = floor_at(box, plane, a, x, y)
        if fz <= z + tol:
            if fz > below_z:
                below, below_z = a, fz
        elif fz < above_z:
            above, above_z = a, fz
    if below >= 0:
        return below, below_z
    if above >= 0:
        return above, above_z
    return -1, np.nan


@numba.njit(cache=True)
def _locate(points, tol, args):
    out = np.empty(points.shape[0], dtype=np.int64)
    for p in range(points.shape[0]):
        x, y, z = points[p, 0], points[p, 1], points[p, 2]
        out[p] = locate_point(x, y, z, tol, False, *args)[0]
    return out


@numba.njit(cache=True)
def _nearest(points, box, plane):
    out = np.empty(points.shape[0], dtype=np.int64)
    for p in range(points.shape[0]):
        best, best_d = 0, np.inf
        for a in range(box.shape[0]):
            dx = max(box[a, 0] - points[p, 0], 0.0, points[p, 0] - box[a, 2])
            dy = max(box[a, 1] - points[p, 1], 0.0, points[p, 1] - box[a, 3])
            x = min(max(points[p, 0], box[a, 0]), box[a, 2])
            y = min(max(points[p, 1], box[a, 1]), box[a, 3])
            dz = points[p, 2] - floor_at(box, plane, a, x, y)
            d = dx * dx + dy * dy + dz * dz
            if d < best_d:
                best, best_d = a, d
        out[p] = best
    return out


@numba.njit(cache=True)
def _floors(points, areas, box, plane):
    out = np.full(points.shape[0], np.nan)
    for p in range(points.shape[0]):
        if areas[p] >= 0:
            out[p] = floor_at(box, plane, areas[p], points[p, 0], points[p, 1])
    return out


def locate(index: AreaIndex, points: np.ndarray) -> np.ndarray:
    """Area index containing each point in xy whose floor is at or just below it (the highest
    such floor, so stacked floors resolve by height); else the lowest floor above; -1 off mesh."""
    return _locate(points, FLOOR_TOLERANCE, index.kernel_args())


def nearest(index: AreaIndex, points: np.ndarray) -> np.ndarray:
    """The containing area where there is one, else the area whose floor box is closest in 3-D."""
    found = locate(index, points)
    off = found < 0
    if off.any():
        found[off] = _nearest(points[off], index.box, index.plane)
    return found


def floor_heights(index: AreaIndex, points: np.ndarray, areas: np.ndarray) -> np.ndarray:
    return _floors(points, areas, index.box, index.plane)
