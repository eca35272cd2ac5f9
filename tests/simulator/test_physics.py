"""Movement physics: acceleration, friction, stances, jumps, steps, ledges, collisions."""

import numpy as np
import pytest

from simulator.constants import CROUCH_FACTOR, GRAVITY, JUMP_SPEED, WALK_FACTOR
from tests.simulator.helpers import edge_run, hold, open_ground, solo, speed

M4_SPEED = 225.0


@pytest.fixture()
def runner(dust2):
    start = open_ground(dust2) - [0, 250, 0]
    return solo(dust2, start, yaw=90.0)


def test_reaches_top_speed_in_about_half_a_second(runner):
    speeds = []
    runner.step({"CT0": {"forward": 1.0}})
    for _ in range(127):
        runner.step()
        speeds.append(speed(runner))
    first_fast = next(i for i, s in enumerate(speeds) if s >= 0.95 * M4_SPEED) / 128
    assert 0.2 < first_fast < 0.6
    assert max(speeds) <= M4_SPEED * 1.001


def test_stopping_distance_and_time(runner):
    hold(runner, 96, forward=1.0)
    before = runner.games.pf[0, 0, 1]
    runner.step({"CT0": {}})
    speeds = [speed(runner)]
    for _ in range(127):
        runner.step()
        speeds.append(speed(runner))
    travelled = runner.games.pf[0, 0, 1] - before
    assert 30 < travelled < 42  # Source friction from 225 u/s: about 36 units ...
    stop_time = next(i for i, s in enumerate(speeds) if s == 0.0) / 128
    assert stop_time == pytest.approx(0.39, abs=0.05)  # ... in about 0.39 s


@pytest.mark.parametrize(("button", "factor"), [("walk", WALK_FACTOR), ("crouch", CROUCH_FACTOR)])
def test_walk_and_crouch_speeds(runner, button, factor):
    hold(runner, 128, forward=1.0, **{button: True})
    assert speed(runner) == pytest.approx(M4_SPEED * factor, rel=0.02)


def test_diagonal_keys_are_normalised(runner):
    hold(runner, 128, forward=1.0, side=1.0)
    assert speed(runner) == pytest.approx(M4_SPEED, rel=0.01)


def test_jump_height_and_landing(runner):
    floor = runner.games.pf[0, 0, 2]
    path = hold(runner, 128, jump=True)
    heights = np.array([p[2] for p in path]) - floor
    assert heights.max() == pytest.approx(JUMP_SPEED**2 / (2 * GRAVITY), abs=1.0)  # ≈ 57
    assert heights[-1] == pytest.approx(0.0, abs=1e-6)
    landed = np.flatnonzero(heights[1:] == 0)[0] / 128
    assert landed == pytest.approx(2 * JUMP_SPEED / GRAVITY, abs=0.03)
    # holding jump does not jump again (no auto-bunnyhop)
    assert (heights[int(0.9 * 128) :] == 0).all()


def test_random_walk_never_leaves_the_mesh_or_passes_walls(dust2):
    rng = np.random.default_rng(5)
    sim = solo(dust2, dust2.centres[dust2.areas_of_place("LongA")[3]])
    pads = dust2.area_index.pads
    for _ in range(60):
        cmd = {
            "forward": float(rng.uniform(-1, 1)),
            "side": float(rng.uniform(-1, 1)),
            "jump": bool(rng.random() < 0.1),
            "yaw_delta": float(rng.normal(0, 2)),
        }
        for p in hold(sim, 32, **cmd):
            # on a nav area, or in a gap it bridges to a connected neighbour
            lo, hi = dust2.nav.box_min - pads[:, :2], dust2.nav.box_max + pads[:, 2:]
            assert np.all((lo <= p[:2]) & (p[:2] <= hi), axis=1).any()
            area = dust2.nearest_area(p + [0, 0, 1])[0]
            edge = np.clip(p[:2], lo[area], hi[area])
            assert dust2.floor_z(np.r_[edge, p[2] + 1])[0] <= p[2] + 1e-6


def test_running_into_a_wall_slides_along_it(dust2):
    wall_area = dust2.index_of(1074)[0]  # TopofMid: flat, a straight wall along its west side
    lo, hi = dust2.nav.box_min[wall_area], dust2.nav.box_max[wall_area]
    start = np.r_[(lo + hi) / 2 - [0, 80], dust2.centres[wall_area, 2]]
    sim = solo(dust2, start, yaw=180.0)
    path = hold(sim, 256, forward=1.0)  # run west into the wall
    assert path[-1][0] == pytest.approx(lo[0], abs=0.5)  # stopped at the mesh's edge
    assert path[-64][0] == pytest.approx(lo[0], abs=0.5)
    y0 = path[-1][1]
    sim.set_state(players={"CT0": {"yaw": 135.0}})  # push diagonally into the wall
    path = hold(sim, 96, forward=1.0)
    assert all(p[0] == pytest.approx(lo[0], abs=0.5) for p in path)  # never through it
    assert path[-1][1] - y0 > 80  # slides along it at about 225·sin 45°


def test_stacked_floors_keep_the_lower_player_below(dust2):
    upper, lower = dust2.index_of([8782, 8821])
    lower_point = dust2.centres[lower]
    sim = solo(dust2, lower_point, yaw=90.0)
    for p in hold(sim, 128, forward=1.0):
        assert p[2] < dust2.centres[upper, 2] - 50


def test_drops_off_a_ledge_and_lands_below(dust2):
    start, yaw = edge_run(dust2, 7822, 5268)  # 93 units down
    sim = solo(dust2, start, yaw=yaw)
    low = dust2.centres[dust2.index_of(5268)[0], 2]
    airborne = []
    for _ in range(128):
        hold(sim, 1, forward=1.0)
        airborne.append(sim.observe().airborne[0])
    assert any(airborne)
    assert sim.games.pf[0, 0, 2] == pytest.approx(low, abs=20)


def test_steps_up_small_heights_but_must_jump_onto_boxes(dust2):
    start, yaw = edge_run(dust2, 152, 8638)  # a 31-unit box: above the 18-unit step
    box_floor = dust2.centres[dust2.index_of(8638)[0], 2]
    walker = solo(dust2, start, yaw=yaw)
    hold(walker, 128, forward=1.0)
    assert walker.games.pf[0, 0, 2] < box_floor - 20
    jumper = solo(dust2, start, yaw=yaw)
    hold(jumper, 20, forward=1.0)
    path = hold(jumper, 60, forward=1.0, jump=True)
    on_box = [p for p in path if abs(p[2] - box_floor) < 2]
    assert on_box  # landed on top
    assert max(p[2] for p in path) < box_floor + 30  # after a jump of ~57 from below


def test_players_cannot_pass_through_each_other(dust2):
    from simulator.sim import Simulator
    from tests.simulator.helpers import make_scenario

    c = open_ground(dust2)
    sim = Simulator(dust2)
    sim.reset(
        make_scenario(
            [
                {"team": "CT", "position": tuple(c - [0, 100, 0]), "yaw": 90},
                {"team": "CT", "position": tuple(c + [0, 100, 0]), "yaw": -90},
                {"team": "T", "position": tuple(c + [0, 250, 0])},
            ]
        )
    )
    sim.step({"CT0": {"forward": 1.0}, "CT1": {"forward": 1.0}})
    for _ in range(256):
        sim.step()
        a, b = sim.games.pf[0, 0, :3], sim.games.pf[0, 1, :3]
        assert max(abs(a[0] - b[0]), abs(a[1] - b[1])) >= 32 - 1e-6
    assert sim.games.pf[0, 0, 1] < sim.games.pf[0, 1, 1]  # never swapped sides
