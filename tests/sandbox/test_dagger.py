"""DAgger: the model drives, a shadow demonstrator labels; one iteration end to end on a tiny
model, and the shadow's plans following the player."""

import json

import numpy as np
import pytest
import torch
from typer.testing import CliRunner

from model.config import ModelConfig
from model.data.curate import Samples, curate
from model.data.labels import MISSING
from model.data.store import iterate_batches, read_manifest
from model.movement import RUN, STAND_STILL, WALK, decode, encode, one_hot
from model.train import load_model
from sandbox.agents import AgentSystem
from sandbox.agents.demonstrator import FLANKS, ShadowDemonstrator
from sandbox.agents.routing import PathFollower, move_toward
from sandbox.agents.rulemove import OFFENSE_ROUTES
from sandbox.agents.source import MovementSource
from sandbox.cli import app
from sandbox.data.dagger import DaggerMove, play_round, shadow_labels
from simulator.constants import TICK_RATE
from simulator.scenario import RetakesConfig
from simulator.sim import Simulator
from tests.checkpoint_helpers import random_checkpoint

TINY = ModelConfig(layers=1, width=16, feed_forward=16)


@pytest.fixture(scope="module")
def tiny_checkpoint(tmp_path_factory):
    torch.manual_seed(0)
    return random_checkpoint(tmp_path_factory.mktemp("tiny") / "tiny.pt", TINY)


def _agreement(samples: Samples, labels: np.ndarray) -> float:
    """Share of labelled t-labels that agree with the velocity labels of what was really
    done: both stand, or both move in directions at most one bin apart (a path's heading
    and the velocity of the player on it often fall in neighbouring bins)."""
    both = (labels[..., 0] != MISSING) & (samples.labels[..., 0] != MISSING)
    pairs = zip(labels[..., 0][both], samples.labels[..., 0][both], strict=True)
    return float(np.mean([_close(decode(int(a)), decode(int(b))) for a, b in pairs]))


def _close(a, b) -> bool:
    if a.moving != b.moving:
        return False
    apart = (a.direction - b.direction) % 16
    return not a.moving or min(apart, 16 - apart) <= 1


def test_labels_are_the_shadow_demonstrators_decisions(dust2, tiny_checkpoint):
    start = RetakesConfig(offense=2, defense=1, bombsite="A")
    sim, policy = play_round("t-0", start, ("default", "default"), tiny_checkpoint)
    trace = sim.trace()
    samples = curate(trace, dust2)
    labels = shadow_labels(samples, policy.decisions, trace.meta["tick_rate"])
    ticks = sorted(policy.decisions)
    assert len(ticks) > 10 and ticks[1] - ticks[0] == 16  # asked at every 125 ms decision
    for k, tick in enumerate(samples.tick):
        if tick in policy.decisions:  # on a decision tick, the label is that decision
            asked = policy.decisions[tick] != MISSING
            seen = labels[k, :, 0] != MISSING
            assert np.array_equal(labels[k, seen, 0], policy.decisions[tick][seen])
            assert (asked | ~seen).all()
    # the tiny random model moves its own way: the labels are not what it did ...
    assert _agreement(samples, labels) < 0.4
    # ... while with the demonstrator moving (expert share 1) they are what it did
    sim, policy = play_round("t-0", start, ("default", "default"), tiny_checkpoint, 1.0)
    trace = sim.trace()
    samples = curate(trace, dust2)
    assert _agreement(samples, shadow_labels(samples, policy.decisions, 128)) > 0.6


def test_horizon_labels_are_the_latest_decision_at_that_time():
    samples = Samples(
        raw=np.zeros((4, 10, 16), np.float32),
        labels=np.zeros((4, 10, 3), np.int16),
        alive=np.ones((4, 10), bool),
        tick=np.array([0, 8, 16, 24], np.int32),
        flags=np.zeros((4, 10, 3), bool),
    )
    samples.labels[3, 2] = MISSING  # masked by curation stays masked
    decisions = {t: np.full(10, t // 16, np.int64) for t in (0, 16, 32, 48)}
    decisions[16][4] = MISSING  # not asked (e.g. frozen)
    labels = shadow_labels(samples, decisions, rate=128)
    assert labels[:, 0].tolist() == [[0, 1, 2], [0, 1, 2], [1, 2, 3], [1, 2, 3]]
    assert labels[2, 4].tolist() == [MISSING, 2, 3] and (labels[3, 2] == MISSING).all()
    acting_t125 = shadow_labels(samples, decisions, rate=128, acting_horizon=1)
    assert acting_t125[:, 0].tolist() == [[MISSING, 0, 1], [MISSING, 0, 1], [0, 1, 2], [0, 1, 2]]


def test_a_dagger_iteration_runs_end_to_end(tmp_path, tiny_checkpoint):
    runner = CliRunner()
    bc, dagger = tmp_path / "bc", tmp_path / "dagger"
    result = runner.invoke(app, ["data", "generate", "--rounds", "2", "--out", str(bc)])
    assert result.exit_code == 0, result.output
    result = runner.invoke(
        app,
        ["data", "dagger", "--checkpoint", str(tiny_checkpoint), "--rounds", "2"]
        + ["--out", str(dagger), "--expert-share", "0.2", "--seed", "5"],
    )
    assert result.exit_code == 0, result.output
    rounds = read_manifest(dagger)["rounds"]
    assert [r["id"] for r in rounds] == ["5-0", "5-1"]
    assert {r["labels"] for r in rounds} == {"shadow demonstrator"}
    assert {r["expert_share"] for r in rounds} == {0.2}
    batch = next(iterate_batches(dagger, "train", 4096))
    assert (batch["labels"] >= 0).sum() > 100
    # retrain on the aggregate, starting from the driving model
    result = runner.invoke(
        app,
        ["model", "train", str(bc), str(dagger), "--out", str(tmp_path / "run")]
        + ["--init", str(tiny_checkpoint), "--epochs", "1", "--batch-size", "256"],
    )
    assert result.exit_code == 0, result.output
    run = json.loads((tmp_path / "run" / "run.json").read_text())
    assert run["datasets"] == [str(bc), str(dagger)] and run["init"] == str(tiny_checkpoint)
    assert load_model(tmp_path / "run" / "best.pt").config == TINY  # the init's architecture
    result = runner.invoke(
        app, ["data", "dagger", "--checkpoint", str(tmp_path / "none.pt")]
        + ["--rounds", "1", "--out", str(tmp_path / "x")],
    )  # fmt: skip
    assert result.exit_code == 2 and "not a loadable checkpoint" in result.output


def _moved_by(dust2, players: list[dict], source: MovementSource):
    """(sim, first observation, agents) of a round on A with every player moved by source,
    one tick in."""
    sim = Simulator(dust2)
    obs = sim.reset({"bombsite": "A", "players": players}, seed=0)
    agents = AgentSystem(dust2, default_source="demonstrator", seed=0)
    agents.reset(obs)
    agents.replace_source("demonstrator", source)
    sim.step(agents.act(sim.observe()))
    return sim, obs, agents


def test_the_shadow_takes_the_route_the_player_walks_into(dust2):
    spawn = dust2.centres[dust2.areas_of_place("CTSpawn")[0]].tolist()
    shadow = ShadowDemonstrator(dust2, np.random.default_rng(0))
    sim, _, agents = _moved_by(dust2, [{"team": "CT", "position": spawn}], shadow)
    long_route = OFFENSE_ROUTES["A"][0]
    shadow.state["CT0"].update(route=long_route, waypoint=0)  # it planned to go long
    short = dust2.centres[dust2.areas_of_place("ShortStairs")[0]]
    sim.set_state(players={"CT0": {"position": short.tolist()}})  # the player went short
    for _ in range(32):
        sim.step(agents.act(sim.observe()))
    route = shadow.state["CT0"]["route"]
    assert route != long_route and "ShortStairs" in route
    assert route in (*OFFENSE_ROUTES["A"], *FLANKS["A"])


def test_the_shadow_t_holds_where_it_stops_not_where_it_started(dust2):
    start = dust2.centres[dust2.areas_of_place("BombsiteA")[0]]
    far = dust2.centres[dust2.areas_of_place("BombsiteB")[0]]  # a CT out of sight
    players = [{"team": "T", "position": start.tolist()}, {"team": "CT", "position": far.tolist()}]
    shadow = ShadowDemonstrator(dust2, np.random.default_rng(0))
    sim, _, agents = _moved_by(dust2, players, shadow)
    state = shadow.state["T0"]
    state["delay_until"] = 1e9  # it keeps standing, as a player waiting to set off does
    sampled = state["spot"].copy()
    for _ in range(32):
        sim.step(agents.act(sim.observe()))
    assert np.array_equal(state["spot"], sampled)  # standing at the start shows no spot
    holds = np.flatnonzero(shadow._hold_areas(sim.observe()))
    gone = np.hypot(*(dust2.centres[holds, :2] - start[:2]).T)
    there = dust2.centres[holds[np.argmax((gone > 250) & (gone < 600))]]
    sim.set_state(players={"T0": {"position": there.tolist()}})  # it went there and stopped
    for _ in range(32):
        sim.step(agents.act(sim.observe()))
    assert np.hypot(*(state["spot"] - there)[:2]) < 50


class _Always(MovementSource):
    """A student that gives every player the same command all round."""

    def __init__(self, world, cls: int):
        super().__init__(world, np.random.default_rng(0))
        self.cls = cls

    def query(self, view):
        return {name: one_hot(self.cls) for name in view.players}


def _shadow_decisions(dust2, student: int, delay: float, seconds: float = 4.0):
    """(times s, CT0's shadow decisions, the CT shadow) while CT0 does `student` from the
    start, with the shadow's start delay set to `delay`."""
    spawn = dust2.centres[dust2.areas_of_place("CTSpawn")[0]]
    far = dust2.centres[dust2.areas_of_place("BombsiteB")[0]]  # a T out of sight
    players = [{"team": "CT", "position": spawn.tolist()}, {"team": "T", "position": far.tolist()}]
    shadows = {
        team: ShadowDemonstrator(dust2, np.random.default_rng(k))
        for k, team in enumerate(("CT", "T"))
    }
    mover = DaggerMove(_Always(dust2, student), shadows, np.random.default_rng(2), 0.0)
    sim, obs, agents = _moved_by(dust2, players, mover)
    state = shadows["CT"].state["CT0"]
    state["delay_until"] = state["started"] + delay
    while sim.tick < seconds * TICK_RATE:
        sim.step(agents.act(sim.observe()))
    ticks = np.array(sorted(mover.decisions))
    slot = obs.names.index("CT0")
    return ticks / TICK_RATE, np.array([mover.decisions[t][slot] for t in ticks]), shadows["CT"]


def test_the_shadow_ends_its_start_delay_when_the_player_sets_off(dust2):
    times, chosen, _ = _shadow_decisions(dust2, encode(0), delay=1.9, seconds=3.0)
    assert chosen[0] == STAND_STILL  # its own delay, before it saw the player move
    assert (chosen[1:] != STAND_STILL).all()  # not "stop" to a player already on its way


def test_a_standing_player_keeps_the_shadow_waiting_while_the_demonstrator_could(dust2):
    times, chosen, shadow = _shadow_decisions(dust2, STAND_STILL, delay=0.0, seconds=4.5)
    cfg = shadow.config
    early = (times > 0.2) & (times < cfg.start_delay_max - 0.25)
    assert np.mean(chosen[early] == STAND_STILL) > 0.6  # mostly "wait", as its delay may last
    assert (chosen[early] != STAND_STILL).any()  # and "go" at the rate the demonstrator sets off
    late = times > max(cfg.start_delay_max, cfg.wait_time_max) + 0.2
    assert late.any() and (chosen[late] != STAND_STILL).all()  # no wait lasts this long


class _Toward(MovementSource):
    """A student that runs (or walks, crouches: `stature`) every player to one point (`point`)
    by the shortest path."""

    def __init__(self, world, point, stature=RUN):
        super().__init__(world, np.random.default_rng(0))
        self.point, self.followers = np.asarray(point, dtype=float), {}
        self.stature = stature

    def query(self, view):
        out = {}
        for name in view.players:
            slot = view.slot(name)
            follower = self.followers.setdefault(name, PathFollower(self.world))
            follower.set_goal(self.point)
            target = follower.next_point(view.obs.position[slot], view.obs.area[slot])
            step = move_toward(view.obs.position[slot], target, 250.0, False, self.stature)
            out[name] = one_hot(step)
        return out


def _heading_round(dust2, team: str, start):
    """(sim, agents, the student, the shadow's state of team's player, its slot) of a round
    on A in which a student runs that player from start, labelled by shadows."""
    enemy = {"CT": ("T", "BombsiteB"), "T": ("CT", "CTSpawn")}[team]  # out of sight
    far = dust2.centres[dust2.areas_of_place(enemy[1])[0]].tolist()
    players = [{"team": team, "position": list(start)}, {"team": enemy[0], "position": far}]
    shadows = {
        t: ShadowDemonstrator(dust2, np.random.default_rng(k)) for k, t in enumerate(("CT", "T"))
    }
    student = _Toward(dust2, start)
    mover = DaggerMove(student, shadows, np.random.default_rng(2), 0.0)
    sim, obs, agents = _moved_by(dust2, players, mover)
    name = f"{team}0"
    return sim, agents, student, shadows[team].state[name], obs.names.index(name)


def test_the_shadow_takes_the_route_the_player_heads_for_before_it_gets_there(dust2):
    spawn = dust2.centres[dust2.areas_of_place("CTSpawn")[0]]
    short = dust2.areas_of_place("ShortStairs")
    sim, agents, student, state, slot = _heading_round(dust2, "CT", spawn)
    student.point = dust2.centres[short[0]]
    long_route = OFFENSE_ROUTES["A"][0]
    state.update(route=long_route, waypoint=0, delay_until=0.0)  # it planned to go long
    while state["route"] == long_route and sim.tick < 6 * TICK_RATE:
        sim.step(agents.act(sim.observe()))
    assert sim.observe().area[slot] not in short  # it switched on the way, not on arrival
    assert state["route"] == OFFENSE_ROUTES["A"][2] and state["waypoint"] == 0


def test_the_shadow_t_takes_a_spot_the_player_heads_for(dust2):
    start = dust2.centres[dust2.areas_of_place("BombsiteA")[0]]
    sim, agents, student, state, slot = _heading_round(dust2, "T", start)
    holds = np.flatnonzero(
        ShadowDemonstrator(dust2, np.random.default_rng(0))._hold_areas(sim.observe())
    )
    walk = dust2.geodesic[np.ix_(holds, holds)]
    walk = np.where(np.isfinite(walk), walk, 0)
    a, b = dust2.centres[holds[list(np.unravel_index(np.argmax(walk), walk.shape))]]
    state.update(spot=a.copy(), delay_until=0.0)  # its spot is at one end of the holds,
    student.point = b  # the player runs to the other
    while np.array_equal(state["spot"], a) and sim.tick < 6 * TICK_RATE:
        sim.step(agents.act(sim.observe()))
    position = sim.observe().position[slot]
    assert not np.array_equal(state["spot"], a)
    assert dust2.walking_distance(position, dust2.nearest_area(state["spot"] + [0, 0, 1])[0]) < (
        dust2.walking_distance(position, dust2.nearest_area(a + [0, 0, 1])[0])
    )  # the new spot lies ahead of it, the drawn one behind


def test_the_shadow_takes_the_stature_of_a_player_walking_or_running_near_enemies(dust2):
    """Near a possible enemy the demonstrator walks or runs by a draw made once a round; the
    shadow takes the draw the player shows, so its moving labels keep the player's stature
    (a CT in its spawn, a T on site A out of sight, the shadow's draw the other one)."""
    spawn = dust2.centres[dust2.areas_of_place("CTSpawn")[5]]
    site = dust2.centres[dust2.areas_of_place("BombsiteA")[0]]
    players = [{"team": "CT", "position": spawn.tolist()}, {"team": "T", "position": site.tolist()}]
    for stature, drawn in ((WALK, False), (RUN, True)):
        shadows = {
            t: ShadowDemonstrator(dust2, np.random.default_rng(k))
            for k, t in enumerate(("CT", "T"))
        }
        mover = DaggerMove(_Toward(dust2, site, stature), shadows, np.random.default_rng(2), 0.0)
        sim, obs, agents = _moved_by(dust2, players, mover)
        state = shadows["CT"].state["CT0"]
        state.update(walk=drawn, crouch=False, delay_until=0.0)
        slot, labels = obs.names.index("CT0"), []
        for _ in range(16 * 8):
            obs = sim.observe()
            sim.step(agents.act(obs))
            if obs.tick in mover.decisions:
                labels.append(decode(mover.decisions[obs.tick][slot]))
        walks = [m.stature for m in labels[1:] if m.moving and not m.jump]  # jumps: at ledges
        assert state["walk"] == (stature == WALK) and len(walks) >= 3
        assert all(s == stature for s in walks), walks
