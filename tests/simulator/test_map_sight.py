"""Line of sight, area visibility (PVS) and danger areas."""

import numpy as np
import pytest

from simulator.map import MapError
from simulator.map._reference import compare_pvs, read_area_vis


def _eye(dust2, place):
    return dust2.eyes[dust2.areas_of_place(place)[0]]


def test_los_sees_along_a_corridor_and_not_through_walls(dust2):
    long_a = dust2.eyes[dust2.areas_of_place("LongA")]
    a = np.vstack([long_a[0], _eye(dust2, "TSpawn"), _eye(dust2, "BombsiteA")])
    b = np.vstack([long_a[0] + [30, 0, 0], _eye(dust2, "CTSpawn"), _eye(dust2, "BombsiteB")])
    assert dust2.line_of_sight(a, b).tolist() == [True, False, False]
    assert dust2.line_of_sight(a, a[::-1]).tolist() == dust2.line_of_sight(a[::-1], a).tolist()


def test_los_blocked_under_the_floor_and_off_the_map(dust2):
    eye = _eye(dust2, "Middle")
    below = eye - [0, 0, 200]
    outside = np.array([5000.0, 5000.0, 64.0])
    assert dust2.line_of_sight(np.vstack([eye, eye]), np.vstack([below, outside])).tolist() == [
        False,
        False,
    ]


def test_los_matches_pvs_for_area_eyes(dust2):
    rng = np.random.default_rng(3)
    a, b = rng.integers(0, dust2.n_areas, size=(2, 500))
    a, b = a[a != b], b[a != b]
    assert (dust2.line_of_sight(dust2.eyes[a], dust2.eyes[b]) == dust2.pvs[a, b]).all()


def test_los_shape_errors(dust2):
    with pytest.raises(MapError, match="equal shapes"):
        dust2.line_of_sight(np.zeros((2, 3)), np.zeros((3, 3)))
    with pytest.raises(MapError, match="NaN"):
        dust2.line_of_sight([0, 0, np.inf], [0, 0, 0])


def test_pvs_is_symmetric_and_danger_areas_touch_hidden_ones(dust2):
    pvs, danger = dust2.pvs, dust2.danger
    assert (pvs == pvs.T).all() and not pvs.diagonal().any()
    assert 0.02 < pvs.mean() < 0.15  # the engine sees 4.8% of pairs
    assert not (danger & ~pvs).any()
    touch = (dust2.graph.toarray() > 0) | (dust2.graph.toarray().T > 0)
    for source in (0, 500, 1000):
        hidden = ~pvs[source]
        hidden[source] = False
        for area in dust2.danger_areas(source):
            assert (touch[area] & hidden).any()
        visible_safe = np.setdiff1d(dust2.visible_areas(source), dust2.danger_areas(source))
        for area in visible_safe:
            assert not (touch[area] & hidden).any()


def test_area_visibility_against_the_engine(dust2, csknow):
    scores = compare_pvs(dust2.pvs, read_area_vis(csknow / "de_dust2.area.vis.gz", 1118))
    assert scores["f1"] >= 0.90, scores


def test_reference_reader_rejects_wrong_sizes(tmp_path):
    import gzip

    path = tmp_path / "bad.vis.gz"
    path.write_bytes(gzip.compress(b"\0" * 1000))
    with pytest.raises(MapError, match="not 1118 rows"):
        read_area_vis(path, 1118)
    path.write_bytes(b"not gzip")
    with pytest.raises(MapError, match="cannot read"):
        read_area_vis(path, 1118)
