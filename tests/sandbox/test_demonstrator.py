"""The scripted demonstrator's plans on the real de_dust2 mesh."""

import numpy as np

from sandbox.agents import AgentSystem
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
