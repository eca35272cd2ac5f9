"""The MLMove agent: live features equal curation's, one query serves both teams, full rounds."""

import numpy as np
import pytest
from typer.testing import CliRunner

from model import features as F
from model.config import ModelConfig
from model.data.curate import curate
from model.live import LiveFeatures
from model.movement import N_CLASSES, RUN, STAND_STILL, WALK, encode
from sandbox.agents import AgentSystem
from sandbox.agents.learned import DEFAULT_CHECKPOINT, LearnedMove
from sandbox.agents.view import TeamView
from sandbox.cli import app
from simulator.scenario import RetakesConfig
from simulator.sim import Simulator
from tests.checkpoint_helpers import random_checkpoint


def play(world, seed, agents):
    sim = Simulator(world)
    obs = sim.reset(RetakesConfig(), seed=seed)
    agents.reset(obs)
    return sim, obs


def test_live_tokens_equal_curated_tokens(dust2):
    """The tracker fed tick by tick gives the samples curation makes from the trace."""
    agents = AgentSystem(dust2, default_source="rulemove", seed=3)
    sim, _ = play(dust2, 3, agents)
    live = LiveFeatures(dust2)
    raw = {}
    while sim.result is None:
        obs = sim.observe()
        live.observe(obs)
        if obs.tick % 8 == 0:
            raw[obs.tick] = live.raw(obs)
        sim.step(agents.act(obs))
    samples = curate(sim.trace(), dust2)
    assert len(samples) > 20 and set(samples.tick[:-1]) <= set(raw)  # the last: after the loop
    for tick, expect in zip(samples.tick[:-1], samples.raw, strict=False):
        np.testing.assert_allclose(raw[int(tick)], expect, atol=1e-5, err_msg=f"tick {tick}")


def test_a_full_round_with_mlmove_on_both_teams(dust2):
    assert DEFAULT_CHECKPOINT.exists(), "the bundled checkpoint ships with the project"
    agents = AgentSystem(dust2, default_source="mlmove", seed=5)
    sim, _ = play(dust2, 5, agents)
    ct, t = agents.instances[("CT", "mlmove")], agents.instances[("T", "mlmove")]
    assert ct is t  # one instance, one query per decision for both teams
    start = sim.observe().position.copy()
    moved = 0.0
    while sim.result is None:
        sim.step(agents.act(sim.observe()))
        moved = max(moved, np.linalg.norm(sim.observe().position - start, axis=1).max())
        if sim.tick == 16 * 20:
            dist = agents.movement_distribution("CT0")
            assert dist.shape == (3, N_CLASSES) and np.allclose(dist.sum(-1), 1.0, atol=1e-4)
    assert sim.result.reason in {"bomb_exploded", "bomb_defused", "offense_eliminated"}
    assert moved > 300.0  # the model moves players
    assert agents.inspect("T0")["source"] == "mlmove"


def test_mlmove_options_and_errors(dust2):
    agents = AgentSystem(
        dust2,
        default_source="mlmove",
        source_options={"CT:mlmove": {"argmax": True}, "T:mlmove": {"temperature": 0.5}},
    )
    play(dust2, 1, agents)
    assert agents.instances[("CT", "mlmove")] is not agents.instances[("T", "mlmove")]
    rulemove = AgentSystem(dust2, default_source="rulemove")
    play(dust2, 1, rulemove)
    assert rulemove.movement_distribution("CT0") is None
    with pytest.raises(ValueError, match="temperature must be positive"):
        play(
            dust2,
            1,
            AgentSystem(
                dust2, source_options={"mlmove": {"temperature": 0}}, default_source="mlmove"
            ),
        )


def test_held_sampling_keeps_the_marginal_and_makes_decisions_agree(dust2):
    """hold=8: each decision still follows the model (half stand still, half run east), but
    a decision repeats the one before far more often than independent draws (one in two)."""
    source = LearnedMove(dust2, np.random.default_rng(0), hold=8)
    half = np.zeros(N_CLASSES)
    half[[STAND_STILL, encode(0)]] = 0.5
    choices = np.array([source._sample(3, half) for _ in range(4000)])
    assert set(choices) == {STAND_STILL, encode(0)}
    assert abs(np.mean(choices == STAND_STILL) - 0.5) < 0.1
    assert np.mean(choices[1:] == choices[:-1]) > 0.85
    with pytest.raises(ValueError, match="hold must be at least 1 decision"):
        LearnedMove(dust2, np.random.default_rng(0), hold=0.5)


def test_held_stature_keeps_direction_and_marginal_and_makes_players_keep_their_stature(dust2):
    """stature_hold=1000: moving east, the model torn between running and walking: each
    decision keeps the drawn direction and, over players, walks half the time, but a player
    keeps the stature it drew (independent draws would switch every second decision)."""
    torn = np.zeros(N_CLASSES)
    torn[[STAND_STILL, encode(0, RUN), encode(0, WALK)]] = 1 / 3
    walked, switches = [], 0
    for seed in range(40):
        source = LearnedMove(dust2, np.random.default_rng(seed), stature_hold=1000)
        moves = [source._sample(3, torn) for _ in range(60)]
        assert set(moves) <= {STAND_STILL, encode(0, RUN), encode(0, WALK)}
        statures = [m for m in moves if m != STAND_STILL]
        walked.append(np.mean(np.array(statures) == encode(0, WALK)))
        switches += np.sum(np.diff(statures) != 0)
    assert 0.3 < np.mean(walked) < 0.7 and switches < 10
    with pytest.raises(ValueError, match="stature_hold must be at least 1 decision"):
        LearnedMove(dust2, np.random.default_rng(0), stature_hold=0)


def test_held_move_keeps_the_marginal_and_makes_stops_and_runs_last(dust2):
    """move_hold=8: standing half the time, running east or west the other half: the draws
    still stand half the time and pick both directions, but a decision to stand or move
    repeats the one before far more often than independent draws (one in two), and the
    direction among the moving classes is drawn afresh."""
    source = LearnedMove(dust2, np.random.default_rng(0), move_hold=8)
    split = np.zeros(N_CLASSES)
    split[[STAND_STILL, encode(0), encode(8)]] = 0.5, 0.25, 0.25
    choices = np.array([source._sample(3, split) for _ in range(4000)])
    moving = choices != STAND_STILL
    assert abs(np.mean(moving) - 0.5) < 0.1 and abs(np.mean(choices == encode(0)) - 0.25) < 0.05
    assert np.mean(moving[1:] == moving[:-1]) > 0.85
    both = moving[1:] & moving[:-1]
    assert 0.3 < np.mean(choices[1:][both] != choices[:-1][both]) < 0.7
    with pytest.raises(ValueError, match="move_hold must be at least 1 decision"):
        LearnedMove(dust2, np.random.default_rng(0), move_hold=0.9)


SMALL = dict(layers=1, width=32, feed_forward=64)


def test_mlmove_plays_with_any_checkpoint_config(dust2, tmp_path):
    """Ablation variants (here HISTORY with random weights) drop into the same agent."""
    path = random_checkpoint(tmp_path / "h.pt", ModelConfig(**SMALL, history=True))
    agents = AgentSystem(
        dust2, default_source="mlmove", source_options={"mlmove": {"checkpoint": path}}
    )
    sim, _ = play(dust2, 2, agents)
    for _ in range(16 * 4):
        sim.step(agents.act(sim.observe()))
    assert agents.movement_distribution("CT0").shape == (3, N_CLASSES)


def test_a_motion_model_moves_by_its_t125_horizon(dust2, tmp_path):
    """A motion model reads t's label (the velocity at t) from its input, so its players
    execute the t + 125 ms horizon: the class the command chosen at t produces."""
    config = ModelConfig(**SMALL, history=True, motion=True)
    path = random_checkpoint(tmp_path / "m.pt", config)
    source = LearnedMove(dust2, np.random.default_rng(0), checkpoint=path)
    obs = Simulator(dust2).reset(RetakesConfig(), seed=2)
    source.observe(obs)
    assert source.tokens(obs).shape[-1] == config.input_width
    per_horizon = np.zeros((10, 3, N_CLASSES), np.float32)
    per_horizon[:, 0, STAND_STILL] = per_horizon[:, 1, encode(4)] = per_horizon[:, 2, 1] = 1.0
    source.prefill(obs.tick, per_horizon)
    view = TeamView(dust2, "CT", obs, None, ["CT0"], 0.0, None, [], {})
    assert np.argmax(source.query(view)["CT0"]) == encode(4)
    agents = AgentSystem(
        dust2, default_source="mlmove", source_options={"mlmove": {"checkpoint": tmp_path / "m.pt"}}
    )
    sim, _ = play(dust2, 2, agents)
    for _ in range(16 * 2):
        sim.step(agents.act(sim.observe()))
    # the viewer draws the horizon the player's moves are drawn from
    assert np.array_equal(agents.acted_distribution("CT0"), agents.movement_distribution("CT0")[1])


def test_a_stood_model_counts_how_long_each_player_has_stood_still(dust2, tmp_path):
    """The last input of a stood model is the decisions its player has stood still in a row
    ÷ STOOD_STEPS: zero while it moves, growing by one per standing decision."""
    config = ModelConfig(**SMALL, history=True, stood=True)
    path = random_checkpoint(tmp_path / "s.pt", config)
    source = LearnedMove(dust2, np.random.default_rng(0), checkpoint=path)
    agents = AgentSystem(dust2, default_source="rulemove", seed=4)
    sim, _ = play(dust2, 4, agents)
    counts, speeds = [], []
    while sim.result is None and sim.observe().tick < 64 * 12:
        obs = sim.observe()
        source.observe(obs)
        if obs.tick % 16 == 0:
            tokens = source.tokens(obs)
            assert tokens.shape[-1] == config.input_width
            counts.append(tokens[:, -1] * F.STOOD_STEPS)
            speeds.append(np.linalg.norm(obs.velocity[:, :2], axis=-1) * obs.alive)
        sim.step(agents.act(obs))
    counts, speeds = np.array(counts), np.array(speeds)
    assert counts[0].max() == 0  # no history yet
    steps, later = np.round(np.diff(counts, axis=0)), np.round(counts[1:])
    counted = (steps == 1) | ((steps == 0) & (later == F.STOOD_STEPS))
    assert np.all(counted[later > 0])  # one more per standing decision, or held at the cap
    assert np.all(counts[1:][speeds[1:] > 100] == 0)  # running living players have not stood
    assert counts.max() >= 8  # the RuleMove players wait, so some count up


def test_a_state_flag_model_sees_live_the_flags_curation_records(dust2, tmp_path):
    """A state-flag model's inputs after the time stood still are whether each player walks,
    is crouched and defuses: in play read off the observation, in training off the trace
    (curation), the same at every decision of a demonstrator round that has all three."""
    config = ModelConfig(**SMALL, history=True, motion=True, stood=True, state_flags=True)
    path = random_checkpoint(tmp_path / "w.pt", config)
    source = LearnedMove(dust2, np.random.default_rng(0), checkpoint=path)
    agents = AgentSystem(dust2, default_source="demonstrator", seed=8)
    sim, _ = play(dust2, 8, agents)
    live = {}
    width = len(F.STATE_FLAGS)
    while sim.result is None:
        obs = sim.observe()
        source.observe(obs)
        if obs.tick % 16 == 0:
            tokens = source.tokens(obs)
            assert tokens.shape[-1] == config.input_width
            live[obs.tick] = tokens[:, -width:]
        sim.step(agents.act(obs))
    samples = curate(sim.trace(), dust2)
    ticks = [k for k, tick in enumerate(samples.tick) if tick in live]
    assert len(ticks) > 20
    for k in ticks:
        assert np.array_equal(live[samples.tick[k]], samples.flags[k]), samples.tick[k]
    flags = samples.flags[ticks][samples.alive[ticks]]
    assert flags.any(axis=0).all() and not flags.any(axis=1).all()  # each flag, and none


def test_a_route_model_reads_the_way_to_the_bomb_live(dust2, tmp_path):
    """The last two inputs of a route model are model.route's directions for the observed
    positions: the same function training reads from its datasets."""
    from model.route import route_inputs

    config = ModelConfig(**SMALL, history=True, route=True)
    source = LearnedMove(
        dust2, np.random.default_rng(0), checkpoint=random_checkpoint(tmp_path / "r.pt", config)
    )
    agents = AgentSystem(dust2, default_source="rulemove", seed=4)
    sim, _ = play(dust2, 4, agents)
    for _ in range(3):
        obs = sim.observe()
        source.observe(obs)
        tokens = source.tokens(obs)
        assert tokens.shape[-1] == config.input_width
        expected = route_inputs(dust2, source.features.raw(obs)[None])[0]
        assert np.allclose(tokens[:, -2:], expected)
        assert np.allclose(np.linalg.norm(tokens[obs.alive, -2:], axis=-1), 1.0, atol=1e-4)
        for _ in range(16):
            sim.step(agents.act(sim.observe()))


def test_prior_scale_multiplies_the_route_priors_bonuses(dust2, tmp_path):
    """prior_scale=S plays as a checkpoint whose route prior weights are S times larger;
    a checkpoint without a prior, or a scale that is not positive, is refused by name."""
    import dataclasses

    import torch

    from model.net import MovementModel
    from model.train import save_checkpoint

    config = ModelConfig(layers=1, width=32, feed_forward=64, history=True, route=True)
    config = dataclasses.replace(config, route_prior=True)
    model = MovementModel(config)
    torch.nn.init.normal_(model.route_prior.linear.weight, std=1.0)
    save_checkpoint(tmp_path / "p.pt", model, torch.optim.Adam(model.parameters()), [])
    model.route_prior.linear.weight.data.mul_(3.0)
    save_checkpoint(tmp_path / "p3.pt", model, torch.optim.Adam(model.parameters()), [])
    package = ["model", "package", str(tmp_path / "p.pt"), "--prior-scale", "3"]
    result = CliRunner().invoke(app, [*package, "--out", str(tmp_path / "packed.pt")])
    assert result.exit_code == 0, result.output
    obs = Simulator(dust2).reset(RetakesConfig(), seed=1)
    got = {}
    for name, path, scale in (
        ("scaled", "p.pt", 3.0),
        ("plain", "p.pt", 1.0),
        ("tripled", "p3.pt", 1.0),
        ("packaged", "packed.pt", 1.0),
    ):
        source = LearnedMove(dust2, np.random.default_rng(0), tmp_path / path, prior_scale=scale)
        source.observe(obs)
        got[name] = source.model.query(source.tokens(obs), obs.alive & obs.present)
    np.testing.assert_allclose(got["scaled"], got["tripled"], atol=1e-5)
    np.testing.assert_allclose(got["packaged"], got["tripled"], atol=1e-5)
    assert np.abs(got["scaled"] - got["plain"]).max() > 1e-3
    bare = random_checkpoint(tmp_path / "bare.pt", ModelConfig(layers=1, width=32, history=True))
    package = ["model", "package", str(bare), "--prior-scale", "2", "--out", str(tmp_path / "b")]
    result = CliRunner().invoke(app, package)
    assert result.exit_code != 0 and "needs a positive scale and a checkpoint with a route" in (
        result.output
    )
    with pytest.raises(ValueError, match="prior_scale scales a route prior: .* has none"):
        LearnedMove(dust2, np.random.default_rng(0), bare, prior_scale=2.0)
    with pytest.raises(ValueError, match="prior_scale must be positive"):
        LearnedMove(dust2, np.random.default_rng(0), tmp_path / "p.pt", prior_scale=0.0)
