"""Export parity of the single-thread ONNX Runtime path (alive players only)."""

import dataclasses

import numpy as np
import pytest
import torch

from model.config import ModelConfig
from model.features import N_FEATURES
from model.infer import FastPolicyModel
from model.net import MovementModel


def _fast_and_torch(model, fast, tokens, dead):
    """The fast path's and the torch model's probabilities for one game with `dead` dead."""
    alive = np.ones(10, dtype=bool)
    alive[dead] = False
    with torch.no_grad():
        ref = torch.softmax(
            model(torch.from_numpy(tokens)[None], torch.from_numpy(alive)[None]), dim=-1
        )[0].numpy()
    return fast.query(tokens, alive), ref, alive


@pytest.mark.parametrize(
    "config",
    [
        ModelConfig(layers=2, width=64, feed_forward=128),
        ModelConfig(layers=1, heads=4, width=64, feed_forward=128),
        ModelConfig(layers=2, width=64, feed_forward=128, no_attention=True),
    ],
)
def test_onnx_on_alive_players_matches_torch_within_1e_4(config):
    torch.manual_seed(1)
    model = MovementModel(config).eval()
    fast = FastPolicyModel(model)
    tokens = np.random.default_rng(0).normal(size=(10, N_FEATURES)).astype(np.float32)
    for dead in ([], [4, 8, 9], [0, 1, 2, 3]):
        got, ref, alive = _fast_and_torch(model, fast, tokens, dead)
        assert np.abs(got[alive] - ref[alive]).max() < 1e-4
        assert (got[~alive] == 0).all()
        assert np.allclose(got[alive].sum(-1), 1.0, atol=1e-5)


def test_bench_inference_reports_latency_and_bound():
    import json

    from typer.testing import CliRunner

    from sandbox.cli import app

    result = CliRunner().invoke(app, ["bench", "inference", "--queries", "100"])
    assert result.exit_code == 0, result.output
    out = json.loads(result.output)
    assert {"median_ms", "ratio_to_bound", "amortized_ms_per_tick"} <= set(out)
    for key in ("ten_players", "four_v_three"):
        assert {"p1_ms", "p10_ms", "p90_ms", "p99_ms", "iqr_ms", "flops"} <= set(out[key])
    assert out["four_v_three"]["flops"] < out["ten_players"]["flops"]
    assert out["amortized_ms_per_tick"] == out["median_ms"] / 16


def test_many_games_in_one_call_equal_one_call_each():
    torch.manual_seed(2)
    fast = FastPolicyModel(MovementModel(ModelConfig(layers=2, width=64, feed_forward=128)))
    rng = np.random.default_rng(1)
    tokens = rng.normal(size=(4, 10, N_FEATURES)).astype(np.float32)
    alive = rng.random((4, 10)) > 0.3
    many = fast.query_many(tokens, alive)
    alone = np.stack([fast.query(tokens[g], alive[g]) for g in range(4)])
    assert np.abs(many - alone).max() < 1e-5 and (many[~alive] == 0).all()


def test_endgame_temperature_applies_once_every_t_is_dead():
    torch.manual_seed(3)
    model = MovementModel(ModelConfig(layers=1, width=64, feed_forward=128))
    plain, endgame = FastPolicyModel(model), FastPolicyModel(model, endgame_temperature=0.5)
    tokens = np.random.default_rng(2).normal(size=(2, 10, N_FEATURES)).astype(np.float32)
    alive = np.ones((2, 10), dtype=bool)
    alive[0, 5:] = False  # game 0: every T dead; game 1: all alive
    for g in range(2):
        logits = np.log(plain.query(tokens[g], alive[g])[alive[g]])
        cold = np.exp(2 * logits) / np.exp(2 * logits).sum(-1, keepdims=True)
        want = cold if g == 0 else np.exp(logits)
        got = endgame.query(tokens[g], alive[g])[alive[g]]
        assert np.abs(got - want).max() < 1e-5
        assert np.abs(endgame.query_many(tokens, alive)[g][alive[g]] - want).max() < 1e-5


def test_bench_inference_times_a_route_checkpoints_way_to_the_bomb(tmp_path):
    from sandbox.bench.inference import bench_inference
    from tests.checkpoint_helpers import random_checkpoint

    config = ModelConfig(layers=1, width=32, feed_forward=64, history=True, route=True)
    out = bench_inference(queries=20, checkpoint=random_checkpoint(tmp_path / "r.pt", config))
    route = out["checkpoint"]["route_inputs"]
    assert 0 < route["p10_ms"] <= route["median_ms"] <= route["p90_ms"]
    plain = ModelConfig(layers=1, width=32, feed_forward=64, history=True)
    out = bench_inference(queries=20, checkpoint=random_checkpoint(tmp_path / "p.pt", plain))
    assert "route_inputs" not in out["checkpoint"]


@pytest.mark.parametrize("defusing", [False, True])
def test_onnx_matches_torch_with_a_route_prior_as_the_ts_die(defusing):
    from model.features import IDX_TEAM

    torch.manual_seed(2)
    config = ModelConfig(layers=1, width=64, feed_forward=128, history=True, route=True)
    config = dataclasses.replace(
        config, route_prior=True, state_flags=defusing, prior_defusing=defusing
    )
    model = MovementModel(config).eval()
    torch.nn.init.normal_(model.route_prior.linear.weight, std=2.0)
    fast = FastPolicyModel(model)
    tokens = np.random.default_rng(0).normal(size=(10, config.input_width)).astype(np.float32)
    tokens[:, IDX_TEAM] = np.arange(10) >= 5  # CTs 0-4, Ts 5-9
    if defusing:  # CT 1 defuses: the endgame's other half for every CT
        tokens[:, config.flag_column("defusing")] = np.arange(10) == 1
    angles = np.random.default_rng(1).uniform(0, 2 * np.pi, 10)
    tokens[:, -2:] = np.stack([np.cos(angles), np.sin(angles)], axis=-1)
    for dead in ([], [5, 6, 7, 8], [5, 6, 7, 8, 9], [0, 9]):  # the last T's death flips the CTs
        got, ref, alive = _fast_and_torch(model, fast, tokens, dead)
        assert np.abs(got[alive] - ref[alive]).max() < 1e-4
