"""Retakes rules: explosion, defuse (and its interruptions), eliminations, random mode."""

import numpy as np
import pytest

from simulator.scenario import RetakesConfig, random_retake
from simulator.sim import Simulator
from tests.simulator.helpers import make_scenario


def at_bomb(world, time_left=40.0, kit=True, t_alive=True):
    sim = Simulator(world)
    bomb = world.plant_position("A")
    far_t = world.centres[world.areas_of_place("TSpawn")[0]]
    sim.reset(
        make_scenario(
            [
                {"team": "CT", "position": tuple(bomb + [20, 0, 0]), "defuse_kit": kit},
                {"team": "T", "position": tuple(far_t)},
            ],
            time_left=time_left,
        )
    )
    if not t_alive:
        sim.set_state(players={"T0": {"alive": False}})
    return sim


def test_bomb_explodes_when_time_runs_out(dust2):
    sim = at_bomb(dust2, time_left=1.0)
    sim.run(200)
    assert sim.result.winner == "T" and sim.result.reason == "bomb_exploded"
    assert sim.result.end_tick == 128


@pytest.mark.parametrize(("kit", "seconds"), [(True, 5.0), (False, 10.0)])
def test_defuse_takes_5_s_with_a_kit_and_10_without(dust2, kit, seconds):
    sim = at_bomb(dust2, kit=kit)
    sim.step({"CT0": {"use": True}})
    assert sim.observe().defusing[0]
    sim.run(int(seconds * 128) - 2)
    assert sim.result is None
    sim.run(1)
    assert sim.result.winner == "CT" and sim.result.reason == "bomb_defused"
    assert sim.result.end_tick == seconds * 128


def test_moving_interrupts_the_defuse_and_loses_progress(dust2):
    sim = at_bomb(dust2)
    sim.step({"CT0": {"use": True}})
    sim.run(3 * 128)
    sim.step({"CT0": {"use": True, "side": 1.0}})
    assert not sim.observe().defusing[0]
    sim.step({"CT0": {"use": True}})
    sim.run(3 * 128)
    assert sim.result is None  # 3 s after restarting: not done
    sim.run(2 * 128)
    assert sim.result.reason == "bomb_defused"


def test_dying_interrupts_the_defuse(dust2):
    sim = at_bomb(dust2)
    sim.step({"CT0": {"use": True}})
    sim.run(2 * 128)
    sim.set_state(players={"CT0": {"alive": False}})
    sim.run(1)
    assert sim.result.reason == "offense_eliminated" and sim.result.winner == "T"


def test_defuse_out_of_range_does_nothing(dust2):
    sim = Simulator(dust2)
    bomb = dust2.plant_position("A")
    far = dust2.centres[dust2.areas_of_place("LongA")[0]]
    sim.reset(
        make_scenario(
            [{"team": "CT", "position": tuple(far)}, {"team": "T", "position": tuple(bomb)}]
        )
    )
    sim.step({"CT0": {"use": True}})
    sim.run(6 * 128)
    assert sim.result is None and not sim.observe().defusing[0]


def test_all_t_dead_does_not_end_the_round(dust2):
    sim = at_bomb(dust2, t_alive=False)
    sim.run(256)
    assert sim.result is None


def test_defuse_beats_an_explosion_in_the_same_tick(dust2):
    sim = at_bomb(dust2, time_left=5.0)
    sim.step({"CT0": {"use": True}})
    sim.run(1000)
    assert sim.result.reason == "bomb_defused" and sim.result.end_tick == 640


def test_random_retakes_mode(dust2):
    sites = set()
    for seed in range(12):
        scenario = random_retake(dust2, RetakesConfig(), np.random.default_rng(seed))
        sites.add(scenario.bombsite)
        teams = [p.team for p in scenario.players]
        assert teams.count("CT") == 4 and teams.count("T") == 3
        bomb = np.array(scenario.bomb_position)
        assert dust2.area_at(bomb + [0, 0, 1])[0] in dust2.bombsite_areas(scenario.bombsite)
        t_dist = [
            np.linalg.norm(np.array(p.position) - bomb) for p in scenario.players if p.team == "T"
        ]
        assert min(t_dist) <= 64  # one T beside the bomb
        positions = np.array([p.position for p in scenario.players])
        gaps = np.linalg.norm(positions[:, None] - positions[None], axis=2)
        assert (gaps + np.eye(len(positions)) * 1e9).min() > 32
        sim = Simulator(dust2)
        obs = sim.reset(scenario)
        assert obs.present.sum() == 7 and obs.weapon[0] == "m4a4" and obs.weapon[5] == "ak47"
    assert sites == {"A", "B"}
    sizes = random_retake(
        dust2, RetakesConfig(offense=5, defense=5, bombsite="B"), np.random.default_rng(0)
    )
    assert len(sizes.players) == 10 and sizes.bombsite == "B"
