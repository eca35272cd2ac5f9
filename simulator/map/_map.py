"""The shared de_dust2 world: one Map object answering vectorised queries over points."""

from __future__ import annotations

import functools
import hashlib
from dataclasses import asdict
from pathlib import Path

import numpy as np

from simulator.constants import EYE_STANDING

from . import _graph, _locate, _sight
from ._asset import NavData, load_nav
from ._build import ASSET_DIR
from ._cache import cached_arrays
from ._errors import MapError
from ._floors import floor_planes, plane_z

EYE_HEIGHT = EYE_STANDING  # area eye points: centre + standing eye height
SITES = ("A", "B")
# a point in an unconnected area walks from the connected areas this near it (units)
STAND_IN_HEIGHT = 64.0
STAND_IN_REACH = 32.0


class Map:
    """de_dust2's nav mesh, walking graph, visibility and bombsites.

    Areas are addressed by index (0..n-1, ascending nav id); `index_of` converts nav ids.
    Point arguments are arrays of shape (n, 3) or a single (3,) point.
    """

    def __init__(self, nav: NavData, sight: _sight.SightConfig | None = None):
        self.nav = nav
        self.sight_config = sight or _sight.SightConfig()
        self.ids = nav.ids
        self.n_areas = len(nav.ids)
        self.places = nav.places
        z = nav.corner_z.mean(axis=1)
        self.centres = np.column_stack([(nav.box_min + nav.box_max) / 2, z])
        self.eyes = self.centres + [0.0, 0.0, EYE_HEIGHT]
        self.stuck = np.isin(nav.ids, _graph.STUCK_AREAS)
        self._id_to_index = {int(a): i for i, a in enumerate(nav.ids)}
        # compiled kernels elsewhere (physics, combat) take these through kernel_args()
        self.floor_plane = floor_planes(nav)
        self.area_index = _locate.build_area_index(nav, self.floor_plane)
        self.sight_grid = _sight.build_sight_grid(nav, self.floor_plane, self.sight_config)
        self.graph = _graph.walk_graph(nav.ids, nav.connections, self.centres)
        self._portal_cache: dict[tuple[int, int], np.ndarray] = {}

    # --- areas and points -------------------------------------------------------------------
    def index_of(self, area_ids) -> np.ndarray:
        """Area indices of nav area ids; unknown ids raise MapError naming them."""
        ids = np.atleast_1d(np.asarray(area_ids)).ravel()
        unknown = [int(a) for a in ids if int(a) not in self._id_to_index]
        if unknown:
            raise MapError(
                f"unknown nav area id(s) {unknown[:10]}; de_dust2 ids run "
                f"{self.ids[0]}..{self.ids[-1]} ({self.n_areas} areas)"
            )
        return np.array([self._id_to_index[int(a)] for a in ids], dtype=np.int64)

    def area_at(self, points) -> np.ndarray:
        """Index of the area under each point (the floor at or just below it), -1 off the mesh."""
        return _locate.locate(self.area_index, _points(points))

    def nearest_area(self, points) -> np.ndarray:
        """Like area_at, but points off the mesh get the nearest area instead of -1."""
        return _locate.nearest(self.area_index, _points(points))

    def floor_z(self, points) -> np.ndarray:
        """Floor height under each point (NaN off the mesh)."""
        pts = _points(points)
        return _locate.floor_heights(self.area_index, pts, _locate.locate(self.area_index, pts))

    def floor_in_area(self, area: int, xy) -> float:
        """Floor height of one given area at (x, y), clamped to the area's box."""
        self._check_areas([area])
        return float(plane_z(self.nav, self.floor_plane[area], int(area), np.asarray(xy)[:2]))

    def drop_point(self, xy, z_hint: float) -> np.ndarray:
        """Where something dropped at (x, y) lands: on the floor of the area under (x, y)
        nearest in height to z_hint (stacked floors), else at the nearest point of the mesh."""
        x, y = float(xy[0]), float(xy[1])
        inside = np.flatnonzero(
            (self.nav.box_min[:, 0] <= x) & (x <= self.nav.box_max[:, 0])
            & (self.nav.box_min[:, 1] <= y) & (y <= self.nav.box_max[:, 1])
        )  # fmt: skip
        if len(inside) == 0:
            area = int(self.nearest_area(np.array([x, y, z_hint]))[0])
            xy = np.clip([x, y], self.nav.box_min[area], self.nav.box_max[area])
            return np.r_[xy, self.floor_in_area(area, xy)]
        floors = np.array([self.floor_in_area(a, (x, y)) for a in inside])
        return np.array([x, y, floors[np.argmin(np.abs(floors - z_hint))]])

    def place_at(self, points) -> list[str]:
        """Place name under each point ('' off the mesh or in an unnamed area)."""
        return self.place_of(self.area_at(points))

    def place_of(self, areas) -> list[str]:
        idx = np.atleast_1d(np.asarray(areas, dtype=np.int64))
        places = self.nav.place[np.clip(idx, 0, self.n_areas - 1)]
        named = (idx >= 0) & (places >= 0)
        return [self.places[p] if ok else "" for ok, p in zip(named, places, strict=True)]

    def areas_of_place(self, place: str) -> np.ndarray:
        if place not in self.places:
            raise MapError(f"unknown place {place!r}; places are {', '.join(self.places)}")
        return np.flatnonzero(self.nav.place == self.places.index(place))

    # --- walking ----------------------------------------------------------------------------
    def path(self, start: int, goal: int, avoid: np.ndarray | None = None) -> list[int]:
        """A* path of area indices from start to goal, avoiding the stuck areas (SPEC §2) and
        any other areas marked in `avoid` (bool per area)."""
        self._check_areas([start, goal])
        blocked = self.stuck if avoid is None else self.stuck | avoid
        path = _graph.astar(self.graph, self.centres, int(start), int(goal), blocked)
        if not path:
            raise MapError(f"no walkable path from area {self.ids[start]} to {self.ids[goal]}")
        return path

    def path_between(self, a, b) -> list[int]:
        """A* path between the nearest areas of two points."""
        start, goal = self.nearest_area(np.vstack([_points(a), _points(b)]))
        return self.path(start, goal)

    @property
    def geodesic(self) -> np.ndarray:
        """(n, n) walking distance between area centres (inf where unreachable)."""
        return self._derived["geodesic"]

    def walking_distance(self, point, goal: int) -> float:
        """Walking distance from a point to the centre of area `goal`: through the point's
        area or one of its neighbours, whichever is shorter (finer than area-to-area)."""
        return float(self.walking_distances(point, [goal])[0])

    def walking_distances(self, point, goals) -> np.ndarray:
        """(len(goals),) walking distance from a point to the centre of each goal area, as
        walking_distance."""
        self._check_areas(goals)
        p = _points(point)[0]
        near = self.walk_starts(p)
        legs = np.linalg.norm(self.centres[near] - p, axis=1)
        return np.min(legs[:, None] + self.geodesic[np.ix_(near, np.asarray(goals))], axis=0)

    def walk_starts(self, point) -> np.ndarray:
        """The areas a walk from point p may set off through: its own and its neighbours; or,
        where its area has no nav connection (74 of de_dust2's, players stand on some), the
        connected areas within STAND_IN_REACH of p at about its height (else the nearest), so
        that such a point is not out of reach."""
        p = _points(point)[0]
        area = int(self.nearest_area(p)[0])
        if self.connected[area]:
            return np.r_[area, self._neighbours(area)]
        nav = self.nav
        gap = np.maximum(np.maximum(nav.box_min[:, :2] - p[:2], p[:2] - nav.box_max[:, :2]), 0)
        reach = np.hypot(*gap.T)
        reach[~self.connected | (np.abs(self.centres[:, 2] - p[2]) > STAND_IN_HEIGHT)] = np.inf
        if not np.isfinite(reach).any():
            return np.array([area])
        return np.flatnonzero(reach <= max(reach.min(), STAND_IN_REACH))

    def next_hops(self, areas, goals) -> np.ndarray:
        """(k,) the neighbour each area's shortest walk to its goal area goes through next
        (geodesic; the goal itself where area == goal, -1 where the goal is out of reach)."""
        areas, goals = np.asarray(areas, dtype=np.int64), np.asarray(goals, dtype=np.int64)
        table, weights = self._neighbour_table
        hops = table[areas]  # (k, degree), -1 padded
        cost = weights[areas] + self.geodesic[np.maximum(hops, 0), goals[:, None]]
        best = np.argmin(np.where(hops >= 0, cost, np.inf), axis=1)
        hop = np.take_along_axis(hops, best[:, None], axis=1)[:, 0]
        reachable = np.isfinite(np.take_along_axis(cost, best[:, None], axis=1)[:, 0])
        return np.where(areas == goals, goals, np.where(reachable, hop, -1))

    def portals(self, a, b) -> np.ndarray:
        """(k, 3) the point of the edge shared by areas a[i] and b[i] nearest b's centre, pulled
        8 units inside the edge's ends so a player does not scrape a wall through the gap (b's
        centre where the two do not touch): where a walk from a into b heads."""
        a, b = np.asarray(a, dtype=np.int64), np.asarray(b, dtype=np.int64)
        nav, centre = self.nav, self.centres[b]
        lo = np.maximum(nav.box_min[a], nav.box_min[b])[:, :2]
        hi = np.minimum(nav.box_max[a], nav.box_max[b])[:, :2]
        wide = hi - lo > 16.0
        inner_lo = np.where(wide, lo + 8.0, (lo + hi) / 2)
        inner_hi = np.where(wide, hi - 8.0, (lo + hi) / 2)
        xy = np.clip(centre[:, :2], inner_lo, inner_hi)
        apart = np.any(lo > hi + 1.0, axis=1)
        return np.where(apart[:, None], centre, np.c_[xy, centre[:, 2]])

    def portal(self, a: int, b: int) -> np.ndarray:
        """portals() of one pair, cached (read-only): walks ask for the same few each decision."""
        key = (int(a), int(b))
        point = self._portal_cache.get(key)
        if point is None:
            point = self.portals([a], [b])[0]
            point.setflags(write=False)
            self._portal_cache[key] = point
        return point

    @functools.cached_property
    def _neighbour_table(self) -> tuple[np.ndarray, np.ndarray]:
        """(n, max degree) each area's out-neighbours (-1 padded) and the edge weights."""
        g = self.graph
        degree = np.diff(g.indptr)
        table = np.full((self.n_areas, max(int(degree.max()), 1)), -1, dtype=np.int64)
        weights = np.full(table.shape, np.inf)
        rows = np.repeat(np.arange(self.n_areas), degree)
        cols = np.arange(len(g.indices)) - np.repeat(g.indptr[:-1], degree)
        table[rows, cols], weights[rows, cols] = g.indices, g.data
        return table, weights

    @functools.cached_property
    def connected(self) -> np.ndarray:
        """(n,) bool: areas with at least one nav connection (in or out)."""
        return self.adjacency.any(axis=1)

    @functools.cached_property
    def adjacency(self) -> np.ndarray:
        """(n, n) bool: areas joined by a nav connection in either direction."""
        joined = self.graph.toarray() > 0
        return joined | joined.T

    def _neighbours(self, area: int) -> np.ndarray:
        g = self.graph
        return g.indices[g.indptr[area] : g.indptr[area + 1]]

    # --- sight ------------------------------------------------------------------------------
    def line_of_sight(self, a, b) -> np.ndarray:
        """Whether each eye point in a sees the matching point in b (both (n, 3))."""
        pa, pb = _points(a), _points(b)
        if pa.shape != pb.shape:
            raise MapError(f"line_of_sight needs equal shapes, got {pa.shape} and {pb.shape}")
        return _sight.rays_clear(pa, pb, *self.sight_grid.kernel_args())

    @property
    def pvs(self) -> np.ndarray:
        """(n, n) bool area visibility between area eye points (centre + 64), symmetric."""
        return self._derived["pvs"]

    @property
    def danger(self) -> np.ndarray:
        """(n, n) bool: danger[s, a] when a is visible from s and touches an area hidden from s."""
        return self._derived["danger"]

    def visible_areas(self, area: int) -> np.ndarray:
        self._check_areas([area])
        return np.flatnonzero(self.pvs[area])

    def danger_areas(self, area: int) -> np.ndarray:
        self._check_areas([area])
        return np.flatnonzero(self.danger[area])

    @functools.cached_property
    def _derived(self) -> dict[str, np.ndarray]:
        floors = hashlib.sha256(self.floor_plane.tobytes()).hexdigest()
        key = f"{self.nav.digest}|{floors}|{asdict(self.sight_config)}"
        return cached_arrays("de_dust2-derived", key, self._compute_derived)

    def _compute_derived(self) -> dict[str, np.ndarray]:
        pvs = _sight.all_pairs_clear(self.eyes, *self.sight_grid.kernel_args())
        adjacency = self.graph.toarray() > 0
        return {
            "pvs": pvs,
            "danger": _sight.danger_matrix(pvs, adjacency),
            "geodesic": _graph.geodesic_matrix(self.graph),
        }

    # --- bombsites --------------------------------------------------------------------------
    def bombsite_areas(self, site: str) -> np.ndarray:
        """Area indices of bombsite 'A' or 'B' (the BombsiteA/BombsiteB places)."""
        return self.areas_of_place(f"Bombsite{_site(site)}")

    def to_radar(self, xy: np.ndarray) -> np.ndarray:
        """Radar-image pixel coordinates (column, row) of world x, y (awpy's transform): the
        one map from the world to every top-down picture and grid."""
        (ox, oy), s = self.nav.radar_origin, self.nav.radar_scale
        xy = np.asarray(xy, dtype=np.float64)
        return np.stack([(xy[..., 0] - ox) / s, (oy - xy[..., 1]) / s], axis=-1)

    def plant_position(self, site: str) -> np.ndarray:
        """A plant spot on the site: the centre of the site area nearest the site's
        area-weighted centroid, so it lies on open, walkable floor in the middle of the site."""
        areas = self.bombsite_areas(site)
        size = np.prod(self.nav.box_max[areas] - self.nav.box_min[areas], axis=1)
        centroid = (self.centres[areas, :2] * size[:, None]).sum(axis=0) / size.sum()
        best = areas[np.argmin(np.linalg.norm(self.centres[areas, :2] - centroid, axis=1))]
        return self.centres[best].copy()

    def _check_areas(self, areas) -> None:
        bad = [int(a) for a in areas if not 0 <= int(a) < self.n_areas]
        if bad:
            raise MapError(
                f"area index {bad} out of range 0..{self.n_areas - 1}; "
                "use Map.index_of to convert nav area ids"
            )


def _points(points) -> np.ndarray:
    pts = np.asarray(points, dtype=np.float64)
    if pts.ndim == 1:
        pts = pts[None, :]
    if pts.ndim != 2 or pts.shape[1] != 3:
        raise MapError(f"points must have shape (n, 3) or (3,), got {np.shape(points)}")
    if not np.isfinite(pts).all():
        rows = np.flatnonzero(~np.isfinite(pts).all(axis=1))
        raise MapError(f"points contain NaN or infinity at row(s) {rows[:10].tolist()}")
    return np.ascontiguousarray(pts)


def _site(site: str) -> str:
    if site not in SITES:
        raise MapError(f"unknown bombsite {site!r}; bombsites are 'A' and 'B'")
    return site


@functools.cache
def _load_cached(asset_dir: Path) -> Map:
    return Map(load_nav(asset_dir))


def load_map(asset_dir: Path | None = None) -> Map:
    """The Map for an asset folder (default: the committed one), loaded once per process."""
    return _load_cached(Path(asset_dir or ASSET_DIR).resolve())
