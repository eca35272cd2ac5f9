"""The Agent API: determinism, snapshots, dropped commands, state editing, errors."""

import dataclasses
import json
import warnings

import numpy as np
import pytest

from simulator import _layout as L
from simulator.api import Command, CommandError
from simulator.constants import TICK_RATE
from simulator.scenario import RetakesConfig, ScenarioError, parse_scenario
from simulator.sim import Simulator
from tests.simulator.helpers import make_scenario, open_ground


def scripted_round(world, seed, ticks=1500):
    sim = Simulator(world)
    obs = sim.reset(RetakesConfig(offense=5, defense=5), seed=seed)
    rng = np.random.default_rng(seed)
    for t in range(ticks):
        if t % 16 == 0:
            sim.step(
                {
                    n: {
                        "forward": float(rng.uniform(-1, 1)),
                        "side": float(rng.uniform(-1, 1)),
                        "yaw_delta": float(rng.normal(0, 3)),
                        "fire": bool(rng.random() < 0.5),
                    }
                    for n, ok in zip(obs.names, sim.observe().alive, strict=True)
                    if ok
                }
            )
        else:
            sim.step()
    return sim


def test_same_seed_same_trace(dust2):
    a, b = scripted_round(dust2, 3).trace(), scripted_round(dust2, 3).trace()
    assert np.array_equal(a.pf, b.pf) and np.array_equal(a.pi, b.pi)
    assert a.events == b.events and len(a.events) > 0
    c = scripted_round(dust2, 4).trace()
    assert not np.array_equal(a.pf[-1], c.pf[-1])


def test_snapshot_restore_branches_identically(dust2):
    sim = scripted_round(dust2, 7, ticks=300)
    snap = sim.snapshot()
    sim.step({"CT0": {"forward": 1.0, "fire": True}} if sim.observe().alive[0] else None)
    sim.run(400)
    first, first_trace = sim.observe(), sim.trace()
    sim.restore(snap)
    assert sim.tick == 300
    sim.step({"CT0": {"forward": 1.0, "fire": True}} if sim.observe().alive[0] else None)
    sim.run(400)
    second, second_trace = sim.observe(), sim.trace()
    assert np.array_equal(first.position, second.position)
    assert first.events == second.events
    assert np.array_equal(first_trace.pf, second_trace.pf)
    assert first_trace.events == second_trace.events


def test_a_missing_command_repeats_the_previous_one(dust2):
    ground = open_ground(dust2) - [0, 200, 0]
    scenario = make_scenario(
        [
            {"team": "CT", "position": tuple(ground), "yaw": 90},
            {"team": "T", "position": tuple(ground + [0, 400, 0])},
        ]
    )
    held, repeated = Simulator(dust2), Simulator(dust2)
    held.reset(scenario)
    repeated.reset(scenario)
    cmd = {"forward": 1.0, "yaw_delta": 0.2}
    held.step({"CT0": cmd})
    repeated.step({"CT0": cmd})
    for _ in range(100):
        held.step()  # dropped: repeats
        repeated.step({"CT0": cmd})
    assert np.array_equal(held.games.pf, repeated.games.pf)
    assert held.observe().yaw[0] == pytest.approx(90 + 101 * 0.2)


def test_observe_returns_events_once(dust2):
    sim = scripted_round(dust2, 3)
    events = sim.observe().events
    assert events and sim.observe().events == ()


def test_set_state_edits_and_is_all_or_nothing(dust2):
    sim = Simulator(dust2)
    sim.reset(RetakesConfig(), seed=1)
    target = dust2.centres[dust2.areas_of_place("Middle")[0]]
    sim.set_state(
        players={"CT0": {"position": target + [0, 0, 10], "health": 50, "yaw": -350}},
        time_left=12.5,
    )
    obs = sim.observe()
    assert np.allclose(obs.position[0], target) and obs.health[0] == 50 and obs.yaw[0] == 10
    assert obs.seconds_to_explosion == 12.5
    before = sim.games.copy_arrays()
    with pytest.raises(ScenarioError, match="CT1.health must lie in 1..100"):
        sim.set_state(players={"CT0": {"health": 20}, "CT1": {"health": 0}})
    with pytest.raises(ScenarioError, match="off the nav mesh; nearest valid point"):
        sim.set_state(players={"CT0": {"health": 20}}, bomb_position=(5000, 5000, 0))
    with pytest.raises(ScenarioError, match="unknown field"):
        sim.set_state(players={"CT0": {"speed": 1}})
    with pytest.raises(ScenarioError, match="finite"):
        sim.set_state(players={"CT0": {"position": (0, np.nan, 0)}})
    for a, b in zip(before, sim.games.copy_arrays(), strict=True):
        assert np.array_equal(a, b)


def test_commands_for_unknown_or_dead_players(dust2):
    sim = Simulator(dust2)
    sim.reset(RetakesConfig(), seed=1)  # 4 CT: CT4 is absent
    with pytest.raises(CommandError, match="unknown player 'CT4'; players are CT0, CT1"):
        sim.step({"CT0": {"forward": 1.0}, "CT4": {"forward": 1.0}})
    assert sim.games.cf[0, 0, 0] == 0.0 and sim.tick == 0  # nothing applied
    sim.set_state(players={"CT1": {"alive": False}})
    with pytest.raises(CommandError, match="dead player 'CT1'"):
        sim.step({"CT1": {}})
    with pytest.raises(CommandError, match="CT0.forward must lie in -1..1"):
        sim.step({"CT0": {"forward": 2.0}})
    with pytest.raises(CommandError, match="unknown command field"):
        sim.step({"CT0": {"strafe": 1.0}})
    lenient = Simulator(dust2, strict=False)
    lenient.reset(RetakesConfig(), seed=1)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        lenient.step({"CT4": {"forward": 1.0}, "CT0": {"forward": 1.0}})
    assert "ignored" in str(caught[0].message)
    assert lenient.games.cf[0, 0, 0] == 1.0 and lenient.tick == 1


def _player(**overrides):
    return {"team": "CT", "position": [1062.5, 2662.5, 96.03], **overrides}


@pytest.mark.parametrize(
    ("scenario", "message"),
    [
        ({"bombsite": "A", "players": [_player()], "wind": 3}, "wind: Extra inputs"),
        ({"bombsite": "C", "players": [_player()]}, "bombsite: Input should be 'A' or 'B'"),
        ({"bombsite": "A", "players": [_player(health=0)]}, "players.0.health"),
        ({"bombsite": "A", "players": [_player(health=101)]}, "less than or equal to 100"),
        ({"bombsite": "A", "players": [_player(weapon="awp")]}, "allowed: ak47, m4a4, m4a1s"),
        (
            {"bombsite": "A", "players": [_player(position=[0, float("nan"), 0])]},
            "players.0.position.1",
        ),
        ({"bombsite": "A", "players": [_player()] * 6}, "6 on team CT; at most 5"),
        ({"bombsite": "A", "players": [_player(team="T")]}, "at least one CT"),
        ({"bombsite": "A", "players": [_player(team="X")]}, "players.0.team"),
    ],
)
def test_bad_scenarios_name_the_field(scenario, message):
    with pytest.raises(ScenarioError, match=message):
        parse_scenario(scenario)


def test_off_mesh_positions_report_the_nearest_valid_point(dust2, tmp_path):
    sim = Simulator(dust2)
    bad = {"bombsite": "A", "players": [_player(position=[1062.5, 2662.5, 400.0])]}
    with pytest.raises(
        ScenarioError,
        match=r"players.0.position .* nearest valid point is "
        r"\(1062.5, 2662.5, 96.0\)",
    ):
        sim.reset(bad)
    path = tmp_path / "s.json"
    path.write_text(json.dumps({"bombsite": "A", "players": [_player()]}))
    assert parse_scenario(path).players[0].team == "CT"
    path.write_text("{")
    with pytest.raises(ScenarioError, match="not valid JSON"):
        parse_scenario(path)


def test_api_before_reset_is_a_clear_error(dust2):
    with pytest.raises(RuntimeError, match="call reset"):
        Simulator(dust2).step()


def test_bundled_scenarios_start_rounds(dust2):
    from simulator.scenario import bundled_scenarios

    found = bundled_scenarios()
    assert len(found) >= 2
    for path in found.values():
        obs = Simulator(dust2).reset(parse_scenario(path))
        assert obs.present.sum() == len(json.loads(path.read_text())["players"])


def test_command_checks_catch_each_bad_value_and_buttons_pack_bits():
    Command(forward=1, side=np.float64(-0.5), yaw_delta=3).check("CT0")  # ints, numpy floats
    bad = [("yaw_delta", float("nan")), ("pitch_delta", float("inf")), ("side", -1.5)]
    bad += [("forward", "1"), ("forward", np.float32(0.5))]
    for name, value in bad:
        with pytest.raises(CommandError, match=f"CT0.{name}"):
            Command(**{name: value}).check("CT0")
    assert Command(walk=True, use=True).buttons == L.B_WALK | L.B_USE
    assert Command(crouch=1, jump=True, fire=True, reload=True).buttons == 2 | 4 | 8 | 16


def test_observation_is_a_snapshot_of_the_state(dust2):
    """observe() reads the state arrays field by field; later ticks must not reach back."""
    sim = scripted_round(dust2, 5, ticks=200)
    g = sim.games
    pf, pi = g.pf[0].copy(), g.pi[0].copy()
    obs = sim.observe()
    # from_arrays fills the fields without __init__: a field it forgets must fail here
    assert set(vars(obs)) == {f.name for f in dataclasses.fields(obs)}
    assert np.array_equal(obs.position, pf[:, L.X : L.Z + 1])
    assert np.array_equal(obs.aim_punch, pf[:, [L.PUNCH_PITCH, L.PUNCH_YAW]])
    assert np.array_equal(obs.health, pf[:, L.HEALTH]) and np.array_equal(obs.area, pi[:, L.AREA])
    assert np.array_equal(obs.alive, pi[:, L.ALIVE] == 1)
    assert np.array_equal(obs.is_t, (pi[:, L.TEAM] == 1) & (pi[:, L.PRESENT] == 1))
    assert obs.team == ("CT",) * 5 + ("T",) * 5 and obs.tick == 200
    assert obs.seconds_to_explosion == (g.gi[0, L.EXPLODE_TICK] - 200) / TICK_RATE
    before = {k: np.copy(getattr(obs, k)) for k in ("position", "yaw", "ammo", "alive", "health")}
    for _ in range(64):
        sim.step({n: {"forward": 1.0, "yaw_delta": 2.0, "fire": True} for n in obs.names})
    assert all(np.array_equal(getattr(obs, k), v) for k, v in before.items())
    assert not np.array_equal(sim.observe().yaw, obs.yaw)
