"""Point location, floors, places, paths and walking distances."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from simulator.map import MapError

settings.register_profile("map", max_examples=200, deadline=None)
settings.load_profile("map")


def _inside(dust2, area, u, v):
    lo, hi = dust2.nav.box_min[area], dust2.nav.box_max[area]
    return lo + (hi - lo) * np.array([u, v])


def _covered_by_others(dust2, area, xy):
    lo, hi = dust2.nav.box_min, dust2.nav.box_max
    inside = np.all((lo <= xy) & (xy <= hi), axis=1)
    inside[area] = False
    return inside.any()


@given(st.data())
def test_points_inside_an_area_map_back_to_it(dust2, data):
    area = data.draw(st.integers(0, dust2.n_areas - 1))
    u, v = data.draw(st.floats(0.01, 0.99)), data.draw(st.floats(0.01, 0.99))
    xy = _inside(dust2, area, u, v)
    if _covered_by_others(dust2, area, xy):
        return  # overlaps (stacked floors) are tested on their own below
    floor = dust2.floor_z(np.r_[xy, 1e4])[0]
    height = data.draw(st.floats(0.0, 72.0))
    point = np.r_[xy, floor + height]
    assert dust2.area_at(point)[0] == area
    assert dust2.nearest_area(point)[0] == area
    assert dust2.floor_z(point)[0] == pytest.approx(floor)


def test_stacked_floors_resolve_by_height(dust2):
    lo, hi, z = dust2.nav.box_min, dust2.nav.box_max, dust2.centres[:, 2]
    overlap = np.all(lo[:, None] < hi[None], axis=2) & np.all(lo[None] < hi[:, None], axis=2)
    upper, lower = np.nonzero(overlap & (z[:, None] - z[None, :] > 80))
    assert len(upper) >= 10  # ExtendedA and Short pass over CTSpawn and UnderA
    for a, b in zip(upper, lower, strict=True):
        xy = (np.maximum(lo[a], lo[b]) + np.minimum(hi[a], hi[b])) / 2
        floor_a, floor_b = (dust2.floor_z(np.r_[xy, h])[0] for h in (1e4, z[b] + 1))
        assert dust2.area_at(np.r_[xy, floor_b + 1])[0] != a
        assert dust2.floor_z(np.r_[xy, floor_b + 30])[0] < floor_a - 50
        assert dust2.area_at(np.r_[xy, floor_a + 1])[0] == a


def test_area_at_batch_and_off_mesh(dust2):
    points = np.vstack([dust2.centres[:5] + [0, 0, 10], [[5000.0, 5000.0, 0.0]]])
    assert dust2.area_at(points).tolist() == [0, 1, 2, 3, 4, -1]
    assert np.isnan(dust2.floor_z(points)[-1])
    assert dust2.place_at(points)[-1] == ""


def test_nearest_area_matches_brute_force(dust2):
    rng = np.random.default_rng(1)
    points = rng.uniform([-2500, -1400, -300], [2100, 3400, 400], size=(200, 3))
    got = dust2.nearest_area(points)
    lo, hi = dust2.nav.box_min, dust2.nav.box_max
    for p, a in zip(points, got, strict=True):
        on = dust2.area_at(p)[0]
        if on >= 0:
            assert a == on
            continue
        d_xy = np.linalg.norm(np.maximum(np.maximum(lo - p[:2], 0), p[:2] - hi), axis=1)
        assert d_xy[a] <= d_xy.min() + 400  # 3-D nearest: never far from the xy-nearest


def test_place_names(dust2):
    centre = dust2.centres[dust2.areas_of_place("LongA")[0]] + [0, 0, 5]
    assert dust2.place_at(centre) == ["LongA"]
    with pytest.raises(MapError, match="unknown place 'Long'"):
        dust2.areas_of_place("Long")


@given(st.integers(0, 1117), st.integers(0, 1117))
def test_paths_are_connected_and_optimal(dust2, start, goal):
    if dust2.stuck[start] or dust2.stuck[goal] or not np.isfinite(dust2.geodesic[start, goal]):
        return
    try:
        path = dust2.path(start, goal)
    except MapError:  # only possible when the sole routes cross a stuck area
        return
    assert path[0] == start and path[-1] == goal
    g = dust2.graph
    cost = sum(g[a, b] for a, b in zip(path, path[1:], strict=False))
    assert all(g[a, b] > 0 for a, b in zip(path, path[1:], strict=False))
    assert not dust2.stuck[path].any()
    assert cost >= dust2.geodesic[start, goal] - 1e-2


def test_geodesic_at_least_straight_line(dust2):
    straight = np.linalg.norm(dust2.centres[:, None] - dust2.centres[None], axis=2)
    finite = np.isfinite(dust2.geodesic)
    assert finite.mean() > 0.85
    assert np.all(dust2.geodesic[finite] >= straight[finite] - 1e-2)
    assert np.all(np.diag(dust2.geodesic) == 0)


def test_walking_distance_from_an_unconnected_area(dust2):
    # players walk onto some of the nav's unconnected areas, e.g. nav id 8797 on long A
    # (seen in push_bait_spacing): the distance goes through the connected areas beside it
    isolated = dust2.index_of([8797])[0]
    assert not dust2.connected[isolated] and dust2.connected.sum() == dust2.n_areas - 74
    bomb = int(dust2.nearest_area(dust2.plant_position("A"))[0])
    point = dust2.centres[isolated]
    assert dust2.nearest_area(point)[0] == isolated
    beside = point + [0.0, -60.0, 0.0]  # on the connected floor south of it
    assert dust2.connected[dust2.nearest_area(beside)[0]]
    there, near = dust2.walking_distance(point, bomb), dust2.walking_distance(beside, bomb)
    # 60 units apart; distances through area centres are coarse by about an area's size
    assert np.isfinite(there) and abs(there - near) < 60.0 + 75.0


def test_path_between_points_crosses_the_map(dust2):
    t_spawn = dust2.centres[dust2.areas_of_place("TSpawn")[0]]
    site_b = dust2.plant_position("B")
    path = dust2.path_between(t_spawn, site_b)
    places = set(dust2.place_of(path))
    assert {"TSpawn", "BombsiteB"} <= places
    assert places & {"UpperTunnel", "MidDoors", "BDoors"}


def test_bombsites_and_plant_positions(dust2):
    for site in ("A", "B"):
        areas = dust2.bombsite_areas(site)
        assert len(areas) > 10
        assert dust2.area_at(dust2.plant_position(site) + [0, 0, 1])[0] in areas
    with pytest.raises(MapError, match="bombsites are 'A' and 'B'"):
        dust2.bombsite_areas("C")


@pytest.mark.parametrize(
    ("points", "message"),
    [
        ([[0.0, 0.0, np.nan]], r"NaN or infinity at row\(s\) \[0\]"),
        ([[0.0, 0.0]], r"shape \(n, 3\) or \(3,\), got \(1, 2\)"),
        (np.zeros((2, 3, 1)), r"got \(2, 3, 1\)"),
    ],
)
def test_bad_points_are_named(dust2, points, message):
    for query in (dust2.area_at, dust2.nearest_area, dust2.floor_z, dust2.place_at):
        with pytest.raises(MapError, match=message):
            query(points)


def test_unknown_area_ids_and_indices(dust2):
    assert dust2.index_of([60, 9153]).tolist() == [0, 1117]
    with pytest.raises(MapError, match=r"unknown nav area id\(s\) \[61\]"):
        dust2.index_of([60, 61])
    with pytest.raises(MapError, match="out of range 0..1117"):
        dust2.path(0, 5000)
    with pytest.raises(MapError, match="out of range"):
        dust2.danger_areas(-1)


def test_next_hops_follow_the_shortest_walk(dust2):
    """The next hop of each area's geodesic walk to a goal is the second area of an A* path
    to it where A*'s path is as long (A* avoids the stuck areas, the geodesic does not)."""
    rng = np.random.default_rng(3)
    starts, goals = rng.integers(0, dust2.n_areas, (2, 120))
    hops = dust2.next_hops(starts, goals)
    checked = 0
    for a, g, hop in zip(starts, goals, hops, strict=True):
        if not np.isfinite(dust2.geodesic[a, g]):
            assert hop == -1
            continue
        path = dust2.path(int(a), int(g))
        length = sum(
            np.linalg.norm(dust2.centres[p] - dust2.centres[q])
            for p, q in zip(path, path[1:], strict=False)
        )
        if a == g:
            assert hop == g
        elif abs(length - dust2.geodesic[a, g]) < 1e-2 * length:
            through = np.linalg.norm(dust2.centres[a] - dust2.centres[hop]) + dust2.geodesic[hop, g]
            assert through == pytest.approx(dust2.geodesic[a, g], rel=1e-4)  # ties may differ
            checked += 1
    assert checked > 80


def test_portals_lie_on_the_shared_edge_inside_its_ends(dust2):
    g = dust2.graph
    a = np.repeat(np.arange(dust2.n_areas), np.diff(g.indptr))[:400]
    b = g.indices[:400]
    points = dust2.portals(a, b)
    lo = np.maximum(dust2.nav.box_min[a], dust2.nav.box_min[b])[:, :2]
    hi = np.minimum(dust2.nav.box_max[a], dust2.nav.box_max[b])[:, :2]
    touching = ~np.any(lo > hi + 1.0, axis=1)
    assert touching.mean() > 0.9
    inside = (points[:, :2] >= np.minimum(lo, hi) - 1e-6) & (
        points[:, :2] <= np.maximum(lo, hi) + 1e-6
    )
    assert inside[touching].all()
    assert np.allclose(points[~touching], dust2.centres[b[~touching]])
    assert np.allclose(points[:, 2], dust2.centres[b, 2])
