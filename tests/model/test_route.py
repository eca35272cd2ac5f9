"""The route input: where each player's shortest walk to the bomb heads next."""

import numpy as np

from model import features as F
from model.route import route_inputs
from sandbox.agents.routing import PathFollower


def _raw(points: np.ndarray, bomb: np.ndarray, alive: np.ndarray) -> np.ndarray:
    """(S, 10, N_RAW) raw tokens with these positions, bomb and alive flags (the rest zero)."""
    raw = np.zeros((len(points), 10, F.N_RAW), dtype=np.float32)
    raw[..., :3] = points
    raw[..., 3] = alive
    raw[..., -3:] = bomb[:, None, :]
    return raw


def test_the_route_heads_where_the_demonstrators_path_follower_heads(dust2):
    rng = np.random.default_rng(5)
    areas = rng.choice(np.flatnonzero(dust2.connected & ~dust2.stuck), 200)
    points = dust2.centres[areas]
    bomb = dust2.plant_position("B")
    way = route_inputs(dust2, _raw(points.reshape(20, 10, 3), np.tile(bomb, (20, 1)), True))
    way = way.reshape(-1, 2)
    agree = []
    for point, area, direction in zip(points, areas, way, strict=True):
        follower = PathFollower(dust2)
        follower.set_goal(bomb)
        target = follower.next_point(point, int(area))
        if target is None or np.linalg.norm((target - point)[:2]) < 1.0:
            continue
        heading = (target - point)[:2] / np.linalg.norm((target - point)[:2])
        assert np.isclose(np.linalg.norm(direction), 1.0, atol=1e-5)
        agree.append(heading @ direction > 0.99)
    assert len(agree) > 150 and np.mean(agree) > 0.9  # A* avoids stuck areas; ties differ


def test_the_route_is_the_straight_line_on_the_bombs_area_and_zero_for_the_dead(dust2):
    bomb = dust2.plant_position("A")
    area = int(dust2.area_at(bomb[None] + [0.0, 0.0, 1.0])[0])
    lo, hi = dust2.nav.box_min[area], dust2.nav.box_max[area]
    near = np.r_[(lo[:2] + hi[:2]) / 2 + 0.3 * (hi[:2] - lo[:2]) * [1, -1], bomb[2]]
    points = np.tile(near, (1, 10, 1))
    alive = np.zeros(10, dtype=bool)
    alive[[0, 7]] = True
    way = route_inputs(dust2, _raw(points, bomb[None], alive))[0]
    straight = (bomb - near)[:2] / np.linalg.norm((bomb - near)[:2])
    assert np.allclose(way[0], straight, atol=1e-5) and np.allclose(way[7], straight, atol=1e-5)
    assert np.all(way[~alive] == 0)
