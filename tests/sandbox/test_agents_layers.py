"""The team coordinator (possible areas, danger areas), perception, and full rounds."""

import numpy as np
import pytest

from sandbox.agents import AgentError, AgentSystem
from sandbox.agents._areas import grow_possible, nearest_from, touching
from sandbox.agents.coordinator import ENEMY_SPEED, TeamCoordinator
from sandbox.agents.perception import enemy_sight
from sandbox.view.shapes import box_diagonals
from simulator.scenario import RetakesConfig
from simulator.sim import Simulator
from tests.simulator.helpers import make_scenario


def start(world, players, site="A"):
    sim = Simulator(world)
    obs = sim.reset(make_scenario(players, site=site))
    return sim, obs


@pytest.fixture()
def far_apart(dust2):
    ct = dust2.centres[dust2.areas_of_place("CTSpawn")[0]]
    t = dust2.centres[dust2.areas_of_place("TSpawn")[0]]
    return start(
        dust2, [{"team": "CT", "position": tuple(ct)}, {"team": "T", "position": tuple(t)}]
    )


def test_possible_areas_grow_at_enemy_speed_through_unseen_areas(dust2, far_apart):
    _, obs = far_apart
    coord = TeamCoordinator(dust2, "CT", obs)
    seed = int(obs.area[5])  # pretend the T was just seen where it stands
    coord.possible[5] = False
    coord.possible[5, seed] = True
    coord.arrival[5] = 0.0
    no_sight = np.zeros((10, 10), dtype=bool)
    for step in range(1, 9):  # one second in 125 ms updates
        coord.update(obs, no_sight, step * 0.125)
    reach = dust2.geodesic[seed, np.flatnonzero(coord.possible[5])]
    assert reach.max() <= ENEMY_SPEED * 1.0 + 1e-3  # nothing farther than 250 u in 1 s
    inner = np.flatnonzero((dust2.geodesic[seed] <= 150) & ~coord.visible)
    assert coord.possible[5, inner].all()  # everything unseen within 150 u was reached
    assert not (coord.possible[5] & coord.visible).any()  # pruned by what the team sees


def test_a_seen_enemy_collapses_to_its_area(dust2, far_apart):
    _, obs = far_apart
    coord = TeamCoordinator(dust2, "CT", obs)
    seen = np.zeros((10, 10), dtype=bool)
    seen[0, 5] = True
    coord.hear(obs, seen, 0.0)
    coord.update(obs, seen, 0.125)
    assert np.flatnonzero(coord.possible[5]).tolist() == [obs.area[5]]
    assert coord.sightings[5].by == 0 and coord.in_view == {5}
    lines = box_diagonals(dust2, np.flatnonzero(coord.possible[5]))  # the viewer's lines
    assert lines.shape == (1, 2, 3)


def test_danger_areas_are_unique_visible_and_ranked(dust2):
    b = dust2.plant_position("B")
    spots = [b, dust2.centres[dust2.index_of(3734)[0]], dust2.centres[dust2.index_of(1640)[0]]]
    t = dust2.centres[dust2.areas_of_place("TSpawn")[0]]
    players = [{"team": "CT", "position": tuple(p)} for p in spots]
    _, obs = start(dust2, players + [{"team": "T", "position": tuple(t)}], site="B")
    coord = TeamCoordinator(dust2, "CT", obs)
    no_sight = np.zeros((10, 10), dtype=bool)
    coord.update(obs, no_sight, 0.0)
    danger = coord.danger
    assigned = [a for a in danger.values() if a >= 0]
    assert len(assigned) == 3 and len(set(assigned)) == 3  # unique within the team
    hidden = ~coord.visible
    touch = (dust2.graph.toarray() > 0) | (dust2.graph.toarray().T > 0)
    for s, a in danger.items():
        assert dust2.pvs[obs.area[s], a]  # visible to its player
        assert (touch[a] & hidden).any()  # next to an area the team cannot see
    # the first player's pick is the candidate an enemy could reach soonest
    cand = np.flatnonzero(dust2.pvs[obs.area[0]] & (touch & hidden[None, :]).any(axis=1))
    union = np.flatnonzero(coord.possible[coord.enemies].any(axis=0))
    reach = dust2.geodesic[np.ix_(union, cand)].min(axis=0)
    assert dust2.geodesic[union, danger[0]].min() == pytest.approx(reach.min())
    # assignments hold for a second, then may change
    before = dict(danger)
    coord.update(obs, no_sight, 0.5)
    assert coord.danger == before
    assert len(box_diagonals(dust2, [a for a in coord.danger.values() if a >= 0], True)) == 12


def test_perception_needs_line_of_sight_and_field_of_view(dust2):
    ground = dust2.centres[dust2.index_of(8782)[0]]
    players = [
        {"team": "CT", "position": tuple(ground - [0, 200, 0]), "yaw": 90.0},
        {"team": "T", "position": tuple(ground + [0, 200, 0]), "yaw": 0.0},
    ]
    _, obs = start(dust2, players)
    seen = enemy_sight(dust2, obs)
    assert seen[0, 5] and not seen[5, 0]  # the T looks sideways: 90° off its view
    t_spawn = dust2.centres[dust2.areas_of_place("TSpawn")[0]]
    _, obs = start(dust2, [players[0], {"team": "T", "position": tuple(t_spawn)}])
    assert not enemy_sight(dust2, obs).any()  # walls


@pytest.mark.parametrize("source", ["rulemove", "gamebot", "demonstrator", "idle"])
def test_a_full_round_per_movement_source(dust2, source):
    sim = Simulator(dust2)
    obs = sim.reset(RetakesConfig(), seed=4)
    agents = AgentSystem(dust2, default_source=source, seed=4)
    agents.reset(obs)
    while sim.result is None:
        sim.step(agents.act(sim.observe()))
    assert sim.result.reason in {"bomb_exploded", "bomb_defused", "offense_eliminated"}
    assert agents.inspect("CT0")["source"] == source


def test_a_frozen_copy_replays_the_round_and_shares_only_what_never_changes(dust2):
    sources = {"CT0": "mlmove", "CT1": "gamebot", "CT2": "human", "T0": "demonstrator"}
    sim = Simulator(dust2)
    sim.reset(RetakesConfig(), seed=3)
    agents = AgentSystem(dust2, sources, seed=3)  # the other T players: rulemove
    agents.reset(sim.observe())
    for _ in range(70):
        sim.step(agents.act(sim.observe()))
    at, frozen = sim.snapshot(), agents.snapshot()

    def play(agents, ticks=120):
        for _ in range(ticks):
            sim.step(agents.act(sim.observe()))
        return sim.observe().position.copy()

    went = play(agents)
    sim.restore(at)
    thawed = frozen.thaw()
    assert np.array_equal(play(thawed), went)  # every source remembered its state
    sim.restore(at)
    assert np.array_equal(play(frozen.thaw()), went)  # a copy thaws as often as asked
    assert thawed.world is dust2
    assert thawed.coordinators["CT"].edges is agents.coordinators["CT"].edges
    learned = thawed.instances[("CT", "mlmove")]
    assert learned.model is agents.instances[("CT", "mlmove")].model
    assert thawed.blackboards["CT1"] is not agents.blackboards["CT1"]
    assert thawed.coordinators["T"].possible is not agents.coordinators["T"].possible


def test_teams_mix_sources_and_humans_pass_through(dust2):
    sim = Simulator(dust2)
    obs = sim.reset(RetakesConfig(), seed=2)
    agents = AgentSystem(dust2, {"CT0": "human", "CT1": "gamebot", "T0": "demonstrator"})
    agents.reset(obs)
    assert agents.act(obs).get("CT0") is None  # no key presses yet
    from simulator.api import Command

    agents.set_human_command("CT0", Command(forward=1.0))
    commands = agents.act(sim.observe())
    assert commands["CT0"] == Command(forward=1.0)
    assert {agents.inspect(n)["source"] for n in ("CT1", "CT2", "T0")} == {
        "gamebot",
        "rulemove",
        "demonstrator",
    }
    with pytest.raises(AgentError, match="not a human player"):
        agents.set_human_command("CT1", Command())


def test_one_player_changes_source_mid_round_and_the_others_remember(dust2):
    from simulator.api import Command

    sim = Simulator(dust2)
    obs = sim.reset(RetakesConfig(), seed=2)
    agents = AgentSystem(dust2, seed=2)
    agents.reset(obs)
    for _ in range(40):
        sim.step(agents.act(sim.observe()))
    agents.set_memory("CT1", "T0", obs.position[5], 0.1)
    possible = {e: a.copy() for e, a in agents.team_state("CT").possible.items()}
    agents.set_source("CT0", "human", sim.observe())
    agents.set_human_command("CT0", Command(forward=1.0))
    assert agents.act(sim.observe())["CT0"] == Command(forward=1.0)
    assert agents.inspect("CT1")["memory"]  # the teammate remembers
    after = agents.team_state("CT").possible
    assert all(np.array_equal(possible[e], after[e]) for e in possible)  # so does the team
    agents.set_source("CT0", "gamebot", sim.observe())
    assert agents.inspect("CT0")["source"] == "gamebot" and "CT0" in agents.act(sim.observe())
    with pytest.raises(AgentError, match="unknown movement source"):
        agents.set_source("CT0", "smart", sim.observe())


def test_a_registered_source_moves_its_players(dust2):
    """A new movement source needs only the MovementSource interface and a name."""
    from model.movement import encode, one_hot
    from sandbox.agents import SOURCES, register_source
    from sandbox.agents.source import MovementSource

    class North(MovementSource):
        def query(self, view):
            return {name: one_hot(encode(4)) for name in view.players}

    register_source("north", North)
    try:
        sim = Simulator(dust2)
        obs = sim.reset(RetakesConfig(), seed=3)
        agents = AgentSystem(dust2, {"CT0": "north"}, seed=3)
        agents.reset(obs)
        start = obs.position[0].copy()
        for _ in range(64):
            sim.step(agents.act(sim.observe()))
        assert agents.inspect("CT0")["source"] == "north"
        assert agents.inspect("CT0")["move"] == encode(4)
        dx, dy = sim.observe().position[0, :2] - start[:2]
        assert dy > 10 and abs(dx) < dy / 3  # it went north
    finally:
        del SOURCES["north"]


def test_bad_sources_and_names_are_clear_errors(dust2):
    with pytest.raises(AgentError, match="unknown movement source 'smart'; allowed: "):
        AgentSystem(dust2, {"CT0": "smart"})
    sim = Simulator(dust2)
    obs = sim.reset(RetakesConfig(), seed=1)
    agents = AgentSystem(dust2, {"CT9": "gamebot"})
    with pytest.raises(AgentError, match=r"unknown player\(s\) \['CT9'\]"):
        agents.reset(obs)
    agents = AgentSystem(dust2)
    agents.reset(obs)
    with pytest.raises(AgentError, match="unknown player 'X'"):
        agents.inspect("X")
    with pytest.raises(AgentError, match="unknown team"):
        agents.team_state("spectators")


def test_reset_player_clears_memory(dust2):
    sim = Simulator(dust2)
    obs = sim.reset(RetakesConfig(), seed=1)
    agents = AgentSystem(dust2)
    agents.reset(obs)
    agents.set_memory("CT0", "T0", obs.position[5], 0.0)
    assert agents.inspect("CT0")["memory"]
    agents.reset_player("CT0", obs)
    assert agents.inspect("CT0")["memory"] == {}


def test_area_kernels_on_a_small_graph():
    # a line 0 - 1 - 2 - 3 with 250-unit edges both ways (one second per edge)
    src = np.array([0, 1, 1, 2, 2, 3])
    dst = np.array([1, 0, 2, 1, 3, 2])
    hop = np.full(6, 250.0 / ENEMY_SPEED)
    possible = np.zeros((2, 4), dtype=bool)
    possible[:, 0] = True
    arrival = np.zeros((2, 4))
    hidden = np.zeros(4, dtype=bool)
    grow_possible(possible, arrival, np.array([0]), src, dst, hop, hidden, 2.0)
    assert possible[0].tolist() == [True, True, True, False]  # two hops in two seconds
    assert arrival[0, :3].tolist() == [0.0, 1.0, 2.0]
    assert possible[1].tolist() == [True, False, False, False]  # enemy 1 was not grown
    seen = np.array([False, True, False, False])
    grow_possible(possible, arrival, np.array([1]), src, dst, hop, seen, 5.0)
    assert possible[1].tolist() == [True, False, False, False]  # a seen area blocks the way
    indptr, indices = np.array([0, 1, 3, 5, 6]), np.array([1, 0, 2, 1, 3, 2])
    assert touching(indptr, indices, seen).tolist() == [True, False, True, False]
    distance = np.arange(16.0).reshape(4, 4)
    assert nearest_from(distance, np.array([2, 1]), np.array([3, 0])).tolist() == [7.0, 4.0]
    assert np.isinf(nearest_from(distance, np.array([], dtype=np.int64), np.array([0]))).all()
