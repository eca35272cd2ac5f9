"""The scripted demonstrator's plans on the real de_dust2 mesh."""

import dataclasses

import numpy as np
import pytest

from sandbox.agents import AgentSystem
from sandbox.agents.demonstrator import FLANKS, DemonstratorConfig
from sandbox.agents.routing import ARRIVE
from simulator.constants import TICK_RATE
from simulator.sim import Simulator

B_DOORS = [-1225.0, 2676.0, 78.8]  # the edge of a BDoors area, 30 units from a Hole area's centre


def test_a_ct_at_a_waypoint_spot_it_cannot_enter_goes_on_to_the_bomb(dust2):
    """The Hole waypoint's nearest spot from the B doors is the centre of a Hole area the
    player does not enter: it walks into the gap between the areas, within ARRIVE of the
    spot, and stands in a BDoors area.
    The demonstrator used to stand there for the rest of the round (12% of its CTs' time on
    the 1430 starts' subset); arriving at the spot now counts as reaching the waypoint."""
    far = dust2.centres[dust2.areas_of_place("BombsiteA")[0]]  # a T out of sight
    players = [{"team": "CT", "position": B_DOORS}, {"team": "T", "position": far.tolist()}]
    sim = Simulator(dust2)
    obs = sim.reset({"bombsite": "B", "players": players}, seed=0)
    agents = AgentSystem(dust2, default_source="demonstrator", seed=0)
    agents.reset(obs)
    sim.step(agents.act(sim.observe()))
    demo = agents.instances[("CT", "demonstrator")]
    state = demo.state["CT0"]
    state.update(route=("Hole", "BombsiteB"), waypoint=0, delay_until=0.0)
    hole = dust2.areas_of_place("Hole")
    here = int(sim.observe().area[0])
    spot = dust2.centres[hole[np.argmin(dust2.geodesic[here, hole])]]
    assert here not in hole and ARRIVE < np.hypot(*(spot - B_DOORS)[:2]) < 2 * ARRIVE
    while sim.tick < 3 * TICK_RATE:
        sim.step(agents.act(sim.observe()))
    obs = sim.observe()
    assert state["waypoint"] == 1
    assert np.linalg.norm(obs.position[0, :2] - np.array(B_DOORS[:2])) > 150
    bomb_before = np.linalg.norm(np.array(B_DOORS[:2]) - obs.bomb_position[:2])
    assert np.linalg.norm(obs.position[0, :2] - obs.bomb_position[:2]) < bomb_before


PUSHER = [1162.5, 1087.5, -1.44]  # push_bait_spacing's start: the pusher at the long doors,
FOLLOWER = [1100.0, 487.5, 5.16]  # its teammate about 600 walking units behind


def _pusher_round(dust2, follower_alive: bool, push_spacing: float = 600.0):
    """Both CTs with a start delay to the end of time: (the demonstrator, the simulator)."""
    far = dust2.centres[dust2.areas_of_place("BombsiteB")[0]]
    players = [
        {"team": "CT", "position": PUSHER},
        {"team": "CT", "position": FOLLOWER},
        {"team": "T", "position": far.tolist()},
    ]
    sim = Simulator(dust2)
    obs = sim.reset({"bombsite": "A", "players": players}, seed=0)
    agents = AgentSystem(dust2, default_source="demonstrator", seed=0)
    agents.reset(obs)
    if not follower_alive:
        sim.set_state(players={"CT1": {"alive": False}})
    sim.step(agents.act(sim.observe()))
    demo = agents.instances[("CT", "demonstrator")]
    demo.config = dataclasses.replace(demo.config, push_spacing=push_spacing)
    for state in demo.state.values():
        state["delay_until"] = np.inf
    for _ in range(TICK_RATE):
        sim.step(agents.act(sim.observe()))
    return demo, sim


def test_a_ct_with_a_teammate_close_behind_ends_its_wait_and_the_one_behind_keeps_it(dust2):
    """The push rule (DemonstratorConfig.push_spacing): the CT ahead walks off despite its
    start delay, and its timers stay ended; the CT behind waits. Alone, or with the rule
    off, the CT ahead waits too."""
    demo, sim = _pusher_round(dust2, follower_alive=True)
    speed = np.hypot(*sim.observe().velocity[:2, :2].T)
    assert speed[0] > 100 and speed[1] < 5
    assert demo.state["CT0"]["delay_until"] < np.inf == demo.state["CT1"]["delay_until"]
    for alive, spacing in ((False, 600.0), (True, 0.0)):
        _, sim = _pusher_round(dust2, follower_alive=alive, push_spacing=spacing)
        assert np.hypot(*sim.observe().velocity[0, :2]) < 5


def test_a_pusher_takes_a_main_route(dust2):
    """A flank leads away from the bomb first and would let the teammate behind pass, so a
    CT with a teammate close behind never draws one, even where every CT considers them."""
    players = [{"team": "CT", "position": PUSHER}, {"team": "CT", "position": FOLLOWER}]
    players.append({"team": "T", "position": [400.0, -762.5, 0.03]})

    def first_routes(push_spacing: float) -> set:
        config = DemonstratorConfig(flank_probability=1.0, push_spacing=push_spacing)
        routes = set()
        for seed in range(8):
            obs = Simulator(dust2).reset({"bombsite": "A", "players": players}, seed=seed)
            options = {"CT:demonstrator": {"config": config}}
            agents = AgentSystem(
                dust2, default_source="demonstrator", seed=seed, source_options=options
            )
            agents.reset(obs)
            agents.act(obs)
            routes.add(agents.instances[("CT", "demonstrator")].state["CT0"]["route"])
        return routes

    flanks = set(FLANKS["A"])
    assert first_routes(0.0) & flanks and not first_routes(600.0) & flanks


def test_push_spacing_must_not_be_negative():
    with pytest.raises(ValueError, match="push_spacing must be >= 0"):
        DemonstratorConfig(push_spacing=-1.0)
