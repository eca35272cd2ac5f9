"""Line of sight from geometry built out of the nav mesh alone (no engine data).

The world is a layered 2.5-D grid: each xy cell holds the floor heights of the nav areas over it
(several layers where floors stack, e.g. Catwalk over LowerTunnel). A ray sample is clear when it
lies above a floor and below the next floor up (minus a slab); cells without floor are walls.
Three facts about Source nav meshes shape it:
- areas stop ~16 units (a player's half-width) short of walls, so footprints grow by 16;
- small enclosed holes in the mesh are props or generation gaps, mostly lower than an eye, so
  they become solid only up to a little above their rim's highest floor;
- the eye is 64 units above the floor, so the grid needs no finer vertical detail.
"""

from __future__ import annotations

from dataclasses import dataclass

import numba
import numpy as np
from scipy import ndimage

from ._asset import NavData
from ._locate import floor_at


@dataclass(frozen=True)
class SightConfig:
    cell: float = 8.0  # grid resolution (units)
    dilation: float = 16.0  # footprint growth: nav areas stop a half-width short of walls
    merge: float = 40.0  # floors closer than this in one cell are one layer
    hole_cells: int = 256  # enclosed mesh holes up to this many cells are props ...
    hole_height: float = 32.0  # ... solid to this height above their rim's highest floor
    slab: float = 16.0  # thickness of a floor seen from below
    step: float = 4.0  # ray sampling distance
    tolerance: float = 8.0  # a ray may dip this far below a floor (floors are interpolated)
    layers: int = 8


@dataclass(frozen=True)
class SightGrid:
    origin: np.ndarray  # (2,) float64
    cell: float
    floors: np.ndarray  # (nx, ny, layers) float64 ascending, +inf where unused
    counts: np.ndarray  # (nx, ny) int64
    step: float
    tolerance: float
    slab: float

    def kernel_args(self) -> tuple:
        """The arguments ray_clear takes after the two points."""
        return (
            self.origin,
            self.cell,
            self.floors,
            self.counts,
            self.step,
            self.tolerance,
            self.slab,
        )


def build_sight_grid(
    nav: NavData, plane: np.ndarray, cfg: SightConfig = SightConfig()
) -> SightGrid:
    origin = nav.box_min.min(axis=0) - 4 * cfg.dilation
    nx, ny = ((nav.box_max.max(axis=0) + 4 * cfg.dilation - origin) // cfg.cell + 1).astype(int)
    box = np.column_stack([nav.box_min, nav.box_max])
    floors = np.full((nx, ny, cfg.layers), np.inf)
    counts = np.zeros((nx, ny), dtype=np.int64)
    _rasterize(box, plane, origin, cfg.cell, cfg.dilation, cfg.merge, floors, counts)
    _fill_holes(floors, counts, cfg)
    floors.sort(axis=2)
    return SightGrid(origin, cfg.cell, floors, counts, cfg.step, cfg.tolerance, cfg.slab)


@numba.njit(cache=True)
def _rasterize(box, plane, origin, cell, dilation, merge, floors, counts):
    nx, ny, layers = floors.shape
    for a in range(box.shape[0]):
        i0 = max(int(np.ceil((box[a, 0] - dilation - origin[0]) / cell - 0.5)), 0)
        i1 = min(int(np.floor((box[a, 2] + dilation - origin[0]) / cell - 0.5)), nx - 1)
        j0 = max(int(np.ceil((box[a, 1] - dilation - origin[1]) / cell - 0.5)), 0)
        j1 = min(int(np.floor((box[a, 3] + dilation - origin[1]) / cell - 0.5)), ny - 1)
        for i in range(i0, i1 + 1):
            for j in range(j0, j1 + 1):
                x = origin[0] + (i + 0.5) * cell
                y = origin[1] + (j + 0.5) * cell
                z = floor_at(box, plane, a, x, y)
                merged = False
                for k in range(counts[i, j]):
                    if abs(floors[i, j, k] - z) < merge:
                        floors[i, j, k] = max(floors[i, j, k], z)
                        merged = True
                        break
                if not merged and counts[i, j] < layers:
                    floors[i, j, counts[i, j]] = z
                    counts[i, j] += 1


def _fill_holes(floors: np.ndarray, counts: np.ndarray, cfg: SightConfig) -> None:
    empty = counts == 0
    labels, n = ndimage.label(empty)
    sizes = np.bincount(labels.ravel(), minlength=n + 1)
    small = sizes <= cfg.hole_cells
    small[0] = False  # label 0 is the mesh itself
    holes = small[labels]
    top = np.where(empty, -np.inf, np.max(np.where(np.isinf(floors), -np.inf, floors), axis=2))
    rim = ndimage.maximum_filter(top, size=3)
    rim_top = ndimage.maximum(rim, labels=labels, index=np.arange(n + 1))
    floors[holes, 0] = rim_top[labels[holes]] + cfg.hole_height
    counts[holes] = 1


@numba.njit(cache=True)
def ray_clear(p, q, origin, cell, floors, counts, step, tolerance, slab) -> bool:
    nx, ny = counts.shape
    dx, dy, dz = q[0] - p[0], q[1] - p[1], q[2] - p[2]
    samples = int(np.sqrt(dx * dx + dy * dy + dz * dz) / step)
    for s in range(1, samples):
        t = s / samples
        z = p[2] + dz * t
        i = int((p[0] + dx * t - origin[0]) // cell)
        j = int((p[1] + dy * t - origin[1]) // cell)
        if i < 0 or j < 0 or i >= nx or j >= ny:
            return False
        c = counts[i, j]
        if c == 0 or z < floors[i, j, 0] - tolerance:
            return False
        k = 0
        while k + 1 < c and floors[i, j, k + 1] <= z + tolerance:
            k += 1
        if k + 1 < c and z > floors[i, j, k + 1] - slab:
            return False
    return True


@numba.njit(cache=True)
def rays_clear(a, b, origin, cell, floors, counts, step, tolerance, slab):
    out = np.empty(a.shape[0], dtype=np.bool_)
    for r in range(a.shape[0]):
        out[r] = ray_clear(a[r], b[r], origin, cell, floors, counts, step, tolerance, slab)
    return out


@numba.njit(cache=True, parallel=True)
def all_pairs_clear(eyes, origin, cell, floors, counts, step, tolerance, slab):
    n = eyes.shape[0]
    out = np.zeros((n, n), dtype=np.bool_)
    for a in numba.prange(n):
        for b in range(a + 1, n):
            out[a, b] = ray_clear(
                eyes[a], eyes[b], origin, cell, floors, counts, step, tolerance, slab
            )
    return out | out.T


def danger_matrix(pvs: np.ndarray, adjacency: np.ndarray) -> np.ndarray:
    """danger[s, a]: a is visible from s and touches (either direction) an area hidden from s."""
    touch = (adjacency | adjacency.T).astype(np.float32)
    hidden = (~pvs).astype(np.float32)
    np.fill_diagonal(hidden, 0.0)
    return pvs & ((hidden @ touch) > 0)
