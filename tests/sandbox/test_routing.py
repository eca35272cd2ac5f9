"""The path follower on the real de_dust2 mesh: where a walk stalls, and off the nav graph."""

import numpy as np

from sandbox.agents import AgentSystem
from sandbox.agents.routing import NEAR, STALL_DECISIONS, PathFollower
from simulator.constants import DEFUSE_RANGE, TICK_RATE
from simulator.sim import Simulator

# pro start positions (the shared CSKnow starts) where the demonstrator used to stall
B_LEDGE = [-1257.05, 2653.05, 128.77]  # above B: the path's way through area 8661 is shut
B_BOMB = [-1684.03, 2541.06, 6.03]
OFF_GRAPH = 4303  # a long A area with no nav connection, on the way to the long doors
OUTSIDE_LONG_DOORS = 1433  # the way on to long A leads through the doors' areas
LONG_A = [1288.0, 1062.0, -4.0]


def _ct_round(dust2, position, bombsite, route, waypoint, bomb=None):
    """One demonstrator CT, its T out of sight: (the simulator, the agents, the CT's state)."""
    far = dust2.centres[dust2.areas_of_place("BombsiteA" if bombsite == "B" else "BombsiteB")[0]]
    players = [{"team": "CT", "position": list(position)}, {"team": "T", "position": far.tolist()}]
    sim = Simulator(dust2)
    scenario = {"bombsite": bombsite, "players": players}
    if bomb is not None:
        scenario["bomb_position"] = bomb
    obs = sim.reset(scenario, seed=0)
    agents = AgentSystem(dust2, default_source="demonstrator", seed=0)
    agents.reset(obs)
    sim.step(agents.act(sim.observe()))
    state = agents.instances[("CT", "demonstrator")].state["CT0"]
    state.update(route=route, waypoint=waypoint, delay_until=0.0, wait_until=0.0)
    return sim, agents, state


def _play(sim, agents, seconds):
    while sim.tick < seconds * TICK_RATE and sim.result is None:
        sim.step(agents.act(sim.observe()))
    return sim.observe()


def test_a_ct_stalled_at_a_connection_it_cannot_pass_walks_round_to_the_bomb(dust2):
    """The A* path from above B into the site leads through a gap the player's hull does
    not pass: it used to jump at it for 18 s. After a second without headway the follower
    avoids the area ahead, and the CT reaches the bomb."""
    sim, agents, _ = _ct_round(dust2, B_LEDGE, "B", ("Hole", "BombsiteB"), 1, bomb=B_BOMB)
    obs = _play(sim, agents, 10)
    assert np.linalg.norm(obs.position[0, :2] - obs.bomb_position[:2]) < DEFUSE_RANGE


def test_a_ct_in_an_area_without_connections_walks_off_it(dust2):
    """From an area with no nav connection there is no A* path: the CT used to head
    straight for its waypoint, into the wall. It now steps into the connected area beside it
    and walks the path from there, to the long doors."""
    start = dust2.centres[dust2.index_of([OFF_GRAPH])[0]]
    assert not dust2.connected[dust2.index_of([OFF_GRAPH])[0]]
    sim, agents, state = _ct_round(dust2, start, "A", ("LongDoors", "LongA", "BombsiteA"), 0)
    obs = _play(sim, agents, 8)
    assert state["waypoint"] >= 1 or int(obs.area[0]) in dust2.areas_of_place("LongDoors")
    assert np.linalg.norm(obs.position[0, :2] - start[:2]) > 400


def _stall(follower, position, area):
    """Call the follower from the same spot until a stall is seen: the last answer."""
    for _ in range(STALL_DECISIONS + 1):
        point = follower.next_point(position, area)
    return point


def test_a_stalled_walk_avoids_the_area_ahead_and_replans(dust2):
    start, goal = dust2.centres[dust2.areas_of_place("CTSpawn")[0]], B_BOMB
    follower = PathFollower(dust2)
    follower.set_goal(np.array(goal))
    area = int(dust2.nearest_area(start)[0])
    first = follower.next_point(start, area)
    ahead = follower.path[1]
    again = _stall(follower, start, area)
    assert follower.blocked[ahead] and ahead not in follower.path
    assert follower.path[0] == area and not np.allclose(first, again)


def test_a_stalled_walk_keeps_its_path_where_the_way_round_is_long(dust2):
    """Round the long doors is a walk across T spawn and mid: a CT jammed in the doors by a
    teammate used to take it and stray for the rest of the round. It keeps pressing on."""
    area = int(dust2.index_of([OUTSIDE_LONG_DOORS])[0])
    start = dust2.centres[area]
    follower = PathFollower(dust2)
    follower.set_goal(np.array(LONG_A))
    first = follower.next_point(start, area)
    ahead = follower.path[1]
    again = _stall(follower, start, area)
    assert not follower.blocked.any() and follower.path[1] == ahead
    np.testing.assert_allclose(first, again)


def test_a_walk_stalled_near_its_goal_takes_it_as_reached_until_the_goal_changes(dust2):
    goal = dust2.centres[dust2.areas_of_place("BombsiteA")[0]]
    position = goal + [NEAR - 5.0, 0.0, 0.0]
    area = int(dust2.nearest_area(position)[0])
    follower = PathFollower(dust2)
    follower.set_goal(goal)
    assert follower.next_point(position, area) is not None
    assert _stall(follower, position, area) is None
    assert follower.next_point(position, area) is None  # stays reached: it holds there
    follower.set_goal(dust2.centres[dust2.areas_of_place("BombsiteB")[0]])
    assert follower.next_point(position, area) is not None


def test_a_walk_stalled_far_from_its_goal_in_the_goal_area_keeps_heading_there(dust2):
    nav = dust2.nav
    big = int(np.argmax(np.min(nav.box_max - nav.box_min, axis=1)))  # the roomiest area
    z = dust2.centres[big, 2]
    goal = np.r_[nav.box_min[big] + 10.0, z]
    position = np.r_[nav.box_max[big] - 10.0, z]
    follower = PathFollower(dust2)
    follower.set_goal(goal)
    assert follower.goal_area == big and np.linalg.norm(position - goal) > NEAR
    assert _stall(follower, position, big) is not None and not follower.reached


def test_a_goal_in_an_area_without_connections_is_walked_to_through_its_neighbour(dust2):
    goal = dust2.centres[dust2.index_of([OFF_GRAPH])[0]]
    follower = PathFollower(dust2)
    follower.set_goal(goal)
    assert dust2.connected[follower.goal_area]
    start = dust2.centres[dust2.areas_of_place("LongA")[0]]
    follower.next_point(start, int(dust2.nearest_area(start)[0]))
    assert follower.path and follower.path[-1] == follower.goal_area


def test_path_avoids_the_areas_it_is_told_to(dust2):
    start = int(dust2.nearest_area(dust2.centres[dust2.areas_of_place("CTSpawn")[0]])[0])
    goal = int(dust2.areas_of_place("BombsiteB")[0])
    path = dust2.path(start, goal)
    avoid = np.zeros(dust2.n_areas, dtype=bool)
    avoid[path[len(path) // 2]] = True
    detour = dust2.path(start, goal, avoid)
    assert path[len(path) // 2] not in detour and detour[0] == start and detour[-1] == goal
