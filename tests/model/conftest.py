"""Fixtures shared by the model tests."""

import pytest

from simulator.sim import Simulator
from tests.simulator.helpers import make_scenario, open_ground


@pytest.fixture(scope="module")
def scripted(dust2):
    """CT0 runs north for 2 s, then the T is killed and CT0 runs on for 1 s."""
    ground = open_ground(dust2) - [0, 250, 0]
    t_spawn = dust2.centres[dust2.areas_of_place("TSpawn")[0]]
    sim = Simulator(dust2)
    sim.reset(
        make_scenario(
            [
                {"team": "CT", "position": tuple(ground), "yaw": 90.0},
                {"team": "T", "position": tuple(t_spawn)},
            ],
            time_left=30.0,
        )
    )
    sim.step({"CT0": {"forward": 1.0, "fire": True}})
    sim.run(2 * 128 - 1)
    sim.set_state(players={"T0": {"alive": False}})
    sim.run(128)
    return sim.trace()
