"""Training: metrics, loss curve, best/last checkpoints, resume, safe and checked loading."""

import csv
import dataclasses

import numpy as np
import pytest
import torch
from typer.testing import CliRunner

from model.config import ModelConfig, TrainConfig
from model.data.curate import curate
from model.data.store import DatasetWriter
from model.movement import N_DIRECTIONS
from model.net import MovementModel
from model.train import CheckpointError, load_model, train, warm_start
from sandbox.cli import app

TINY = ModelConfig(layers=1, width=32, feed_forward=64)


@pytest.fixture()
def dataset(dust2, scripted, tmp_path):
    samples = curate(scripted, dust2)
    writer = DatasetWriter(tmp_path / "ds", source="test", split_seed=0, test_fraction=0.5)
    for i in range(8):
        writer.add(f"r{i}", samples)
    writer.close()
    return tmp_path / "ds"


def test_training_writes_metrics_and_resumes(dataset, tmp_path):
    run = tmp_path / "run"
    rows = train(
        dataset, run, TINY, TrainConfig(epochs=2, batch_size=32, learning_rate=3e-3), progress=False
    )
    assert [r["epoch"] for r in rows] == [1, 2]
    assert rows[1]["train_loss"] < rows[0]["train_loss"]  # it learns
    with open(run / "metrics.csv") as f:
        header = next(csv.reader(f))
    assert {"train_loss", "test_loss", "top1_t", "top5_t250"} <= set(header)
    assert (run / "loss.png").stat().st_size > 1000
    rows = train(dataset, run, TINY, TrainConfig(epochs=3, batch_size=32), progress=False)
    assert [r["epoch"] for r in rows] == [1, 2, 3]  # resumed from last.pt
    model = load_model(run / "best.pt", expect=TINY)
    assert model.config == TINY


def test_a_tiny_dataset_is_overfit(dataset, tmp_path):
    config = TrainConfig(epochs=40, batch_size=64, learning_rate=3e-3, position_noise=0.0)
    rows = train(dataset, tmp_path / "run", TINY, config, progress=False)
    assert rows[0]["train_loss"] > 1.0 and rows[-1]["train_loss"] < 0.05
    assert rows[-1]["top1_t"] > 0.95  # the test split holds the same round


def test_checkpoints_refuse_mismatches_and_corruption(dataset, tmp_path):
    run = tmp_path / "run"
    train(dataset, run, TINY, TrainConfig(epochs=1, batch_size=64), progress=False)
    with pytest.raises(CheckpointError, match="not the expected"):
        load_model(run / "best.pt", expect=ModelConfig())
    state = torch.load(run / "best.pt", weights_only=True)
    state["feature_schema"] = 99
    torch.save(state, tmp_path / "old.pt")
    with pytest.raises(CheckpointError, match="feature schema 99"):
        load_model(tmp_path / "old.pt")
    assert warm_start(tmp_path / "old.pt").config == TINY  # same token width: may fine-tune
    state["config"]["features"] = 3
    torch.save(state, tmp_path / "narrow.pt")
    with pytest.raises(CheckpointError, match="takes 3 features per token"):
        warm_start(tmp_path / "narrow.pt")
    (tmp_path / "bad.pt").write_bytes(b"garbage")
    with pytest.raises(CheckpointError, match="not a loadable checkpoint"):
        load_model(tmp_path / "bad.pt")


def test_train_command(dataset, tmp_path):
    result = CliRunner().invoke(
        app,
        [
            "model",
            "train",
            str(dataset),
            "--out",
            str(tmp_path / "r"),
            "--layers",
            "1",
            "--width",
            "32",
            "--feed-forward",
            "64",
            "--epochs",
            "1",
            "--batch-size",
            "64",
        ],
    )
    assert result.exit_code == 0, result.output
    assert '"epoch": 1' in result.output
    result = CliRunner().invoke(
        app, ["model", "train", str(tmp_path / "none"), "--out", str(tmp_path)]
    )
    assert result.exit_code == 2 and "no manifest.json" in result.output


def test_history_models_train_on_the_previous_sample(dataset, tmp_path):
    from model.data.store import iterate_batches
    from model.features import N_FEATURES

    batch = next(iterate_batches(dataset, "train", 64, shuffle=False, history=True))
    tokens = batch["tokens"]
    assert tokens.shape[-1] == 2 * N_FEATURES
    now, before = tokens[..., :N_FEATURES], tokens[..., N_FEATURES:]
    assert np.array_equal(before[0], now[0]) and np.array_equal(before[1], now[1])  # none yet
    assert np.array_equal(before[2], now[0]) and np.array_equal(before[9], now[7])  # 125 ms
    config = ModelConfig(layers=1, width=32, feed_forward=64, history=True)
    rows = train(
        dataset, tmp_path / "h", config, TrainConfig(epochs=1, batch_size=64), progress=False
    )
    assert np.isfinite(rows[0]["test_loss"])
    assert load_model(tmp_path / "h" / "best.pt").config.history


def test_motion_is_the_played_displacement_even_under_position_noise(dataset):
    from model.data.store import iterate_batches
    from model.features import MOTION_SCALE, N_FEATURES, encode_positions

    def first(noise):
        kw = dict(shuffle=False, history=True, motion=True, position_noise=noise)
        return next(iterate_batches(dataset, "train", 64, **kw))["tokens"]

    clean, noisy = first(0.0), first(20.0)
    assert clean.shape[-1] == 2 * N_FEATURES + 3
    assert not np.allclose(clean[..., :3], noisy[..., :3])  # the pair is moved ...
    assert np.allclose(clean[..., -3:], noisy[..., -3:], atol=1e-3)  # ... its displacement not
    assert np.all(clean[0, :, -3:] == 0)  # the first sample of a round has no history
    # sample 9 against sample 7, 125 ms before it: the displacement in units ÷ MOTION_SCALE
    scaled = clean[9, :, :3] - clean[7, :, :3]
    unit = (encode_positions(np.array([1.0, 1.0, 1.0])) - encode_positions(np.zeros(3)))[:3]
    expected = np.clip(scaled / unit / MOTION_SCALE, -2, 2)
    assert np.allclose(clean[9, :, -3:], expected, atol=1e-3)
    assert np.any(np.abs(expected) > 0.2)  # the scripted players do move


def test_noise_scope_encoding_keeps_the_directions_as_played(dataset):
    """noise_scope "encoding": the noise moves only the position encoding of the pair; the
    bomb's direction and distance, the lead and the route are those of the played positions,
    as in live play. "all" noises them too."""
    from model import features as F
    from model.data.store import iterate_batches

    def first(noise, scope="all"):
        kw = dict(shuffle=False, history=True, motion=True, lead=True, route=True)
        kw.update(position_noise=noise, noise_scope=scope)
        return next(iterate_batches(dataset, "train", 64, **kw))["tokens"]

    clean, exact, noisy = first(0.0), first(20.0, "encoding"), first(20.0)
    n, width = F.N_FEATURES, F.POSITION_WIDTH
    encoding = np.zeros(clean.shape[-1], dtype=bool)
    encoding[:width] = encoding[n : n + width] = True
    assert not np.allclose(exact[..., encoding], clean[..., encoding], atol=1e-3)
    assert np.allclose(exact[..., ~encoding], clean[..., ~encoding], atol=1e-3)
    bomb = [F.FEATURE_NAMES.index(f"bomb_direction_{c}") for c in "xy"]
    route = [clean.shape[-1] - 2, clean.shape[-1] - 1]
    for columns in (bomb, route):
        assert not np.allclose(noisy[..., columns], clean[..., columns], atol=1e-3)


def test_training_counts_the_time_stood_still_as_the_live_agent_does(dataset):
    """The stood input of each sample is what the live agent's count (features.stood_steps
    over its 125 ms queries) would be there, even under position noise."""
    from model import features as F
    from model.data.store import iterate_batches

    kw = dict(shuffle=False, history=True, motion=True, stood=True, position_noise=20.0)
    batch = next(iterate_batches(dataset, "train", 200, **kw))
    tokens, stood = batch["tokens"], batch["tokens"][..., -1] * F.STOOD_STEPS
    assert tokens.shape[-1] == 2 * F.N_FEATURES + 4
    n = F.N_FEATURES
    for parity in (0, 1):  # the live agent's queries: every other 16 Hz sample
        count = np.zeros(10)
        for k in range(parity, len(tokens), 2):
            now, before = tokens[k, :, :n], tokens[k, :, n : 2 * n]  # the pair: same noise
            if np.array_equal(now, before):  # paired with itself: a round's first samples
                count, before = np.zeros(10), None
            count = F.stood_steps(count, F.stood_still(now, before))
            assert np.allclose(stood[k], count, atol=1e-4), f"sample {k}"
    alive = batch["alive"]
    assert stood[alive].max() >= 8 and np.mean(stood[alive] == 0) > 0.2  # stands and moves
    assert np.all(stood[:2] == 0)  # no history at the start of the round


def test_a_state_flag_model_trains_on_the_recorded_flags_and_old_datasets_are_refused(
    dataset, dust2, scripted, tmp_path
):
    """A state-flag model's batches end (before the lead and route) with the flags the dataset
    recorded; a dataset made before they were says so and how to remake it; a HISTORY
    checkpoint takes them at zero weight and answers as before."""
    import json

    from model import features as F
    from model.data.store import DatasetError, iterate_batches

    flags = curate(scripted, dust2).flags
    kw = dict(shuffle=False, history=True, motion=True, stood=True, state_flags=True)
    tokens = next(iterate_batches(dataset, "train", len(flags), **kw))["tokens"]
    k = len(F.STATE_FLAGS)
    assert tokens.shape[-1] == 2 * F.N_FEATURES + 3 + 1 + k
    assert np.array_equal(tokens[..., -k:], flags.astype(np.float32))
    manifest = json.loads((dataset / "manifest.json").read_text())
    del manifest["flags"]
    (dataset / "manifest.json").write_text(json.dumps(manifest))
    with pytest.raises(DatasetError, match="state flags None, not.*made again"):
        next(iterate_batches(dataset, "train", 64, **kw))
    history = ModelConfig(layers=1, width=32, feed_forward=64, history=True, motion=True)
    train(dataset, tmp_path / "h", history, TrainConfig(epochs=1, batch_size=64), progress=False)
    before = load_model(tmp_path / "h" / "best.pt")
    after = warm_start(tmp_path / "h" / "best.pt", state_flags=True)
    assert after.config.state_flags and after.config.input_width == history.input_width + k
    x, alive = torch.randn(2, 10, history.input_width), torch.ones(2, 10, dtype=torch.bool)
    flagged = torch.cat([x, torch.ones(2, 10, k)], dim=-1)
    assert torch.allclose(before(x, alive), after(flagged, alive), atol=1e-6)
    with pytest.raises(ValueError, match="need history"):
        ModelConfig(state_flags=True)


def test_motion_is_added_to_a_history_checkpoint_at_zero_weight(dataset, tmp_path):
    from model import features as F

    history = ModelConfig(layers=1, width=32, feed_forward=64, history=True)
    train(dataset, tmp_path / "h", history, TrainConfig(epochs=1, batch_size=64), progress=False)
    before = load_model(tmp_path / "h" / "best.pt")
    after = warm_start(tmp_path / "h" / "best.pt", motion=True)
    assert after.config.motion and after.config.acting_horizon == 1
    tokens = torch.randn(2, 10, history.input_width)
    alive = torch.ones(2, 10, dtype=torch.bool)
    moved = torch.cat([tokens, torch.randn(2, 10, 3)], dim=-1)
    assert torch.allclose(before(tokens, alive), after(moved, alive))  # answers as before
    both = warm_start(tmp_path / "h" / "best.pt", motion=True, stood=True)
    assert both.config.input_width == history.input_width + 4
    stood = torch.cat([moved, torch.rand(2, 10, 1)], dim=-1)
    assert torch.allclose(before(tokens, alive), both(stood, alive), atol=1e-6)
    led = warm_start(tmp_path / "h" / "best.pt", motion=True, stood=True, lead=True)
    assert led.config.input_width == history.input_width + 6
    lead = torch.cat([stood, torch.rand(2, 10, 2)], dim=-1)
    assert torch.allclose(before(tokens, alive), led(lead, alive), atol=1e-6)
    routed = warm_start(tmp_path / "h" / "best.pt", motion=True, route=True)
    assert routed.config.input_width == history.input_width + 5
    # the route takes over the straight line's weights: fed the straight line, it answers as
    # before, whatever the straight line's own (now zero-weight) columns then hold
    straight = [F.FEATURE_NAMES.index(f"bomb_direction_{c}") for c in "xy"]
    way = torch.cat([moved, tokens[..., straight]], dim=-1)
    way[..., straight] = torch.randn(2, 10, 2)
    assert torch.allclose(before(tokens, alive), routed(way, alive), atol=1e-5)
    config = TrainConfig(epochs=1, batch_size=64, learning_rate=1e-3)
    motion = ModelConfig(history=True, motion=True)  # fine-tuning keeps the checkpoint's sizes
    init = tmp_path / "h" / "best.pt"
    rows = train(dataset, tmp_path / "m", motion, config, progress=False, init=init)
    assert np.isfinite(rows[0]["test_loss"])
    assert load_model(tmp_path / "m" / "best.pt").config == after.config
    train(dataset, tmp_path / "plain", TINY, TrainConfig(epochs=1, batch_size=64), progress=False)
    with pytest.raises(CheckpointError, match="needs history"):
        warm_start(tmp_path / "plain" / "best.pt", motion=True)
    with pytest.raises(CheckpointError, match="needs history"):
        warm_start(tmp_path / "plain" / "best.pt", stood=True)
    with pytest.raises(ValueError, match="needs history"):
        ModelConfig(motion=True)
    with pytest.raises(ValueError, match="needs history"):
        ModelConfig(stood=True)
    with pytest.raises(ValueError, match="needs history"):
        ModelConfig(lead=True)
    with pytest.raises(ValueError, match="needs history"):
        ModelConfig(route=True)


def test_a_route_prior_is_added_at_zero_weight_and_learns_at_its_own_rate(dataset, tmp_path):
    routed = ModelConfig(layers=1, width=32, feed_forward=64, history=True, route=True)
    train(dataset, tmp_path / "r", routed, TrainConfig(epochs=1, batch_size=64), progress=False)
    before = load_model(tmp_path / "r" / "best.pt")
    after = warm_start(tmp_path / "r" / "best.pt", route_prior=True)
    assert after.config == dataclasses.replace(routed, route_prior=True)
    tokens, alive = torch.randn(2, 10, routed.input_width), torch.rand(2, 10) > 0.3
    assert torch.allclose(before(tokens, alive), after(tokens, alive))  # answers as before
    init = ["--init", str(tmp_path / "r" / "best.pt"), "--epochs", "1", "--batch-size", "64"]
    run = ["model", "train", str(dataset), "--out", str(tmp_path / "p"), *init]
    result = CliRunner().invoke(app, [*run, "--route-prior", "--prior-rate-scale", "50"])
    assert result.exit_code == 0, result.output
    state = torch.load(tmp_path / "p" / "last.pt", weights_only=True)
    groups = state["optimizer"]["param_groups"]
    assert groups[1]["lr"] == pytest.approx(50 * groups[0]["lr"])  # the prior's group
    assert load_model(tmp_path / "p" / "best.pt").route_prior.linear.weight.abs().sum() > 0
    history = ModelConfig(layers=1, width=32, feed_forward=64, history=True)
    train(dataset, tmp_path / "h", history, TrainConfig(epochs=1, batch_size=64), progress=False)
    with pytest.raises(CheckpointError, match="needs route"):
        warm_start(tmp_path / "h" / "best.pt", route_prior=True)


def test_prior_only_training_moves_the_route_prior_alone(dataset, tmp_path):
    """--prior-only on a model without the route: the route is added for the prior alone
    (its input columns stay zero, the straight line's keep their weights), every other weight
    stays the checkpoint's, and the prior learns."""
    history = ModelConfig(layers=1, width=32, feed_forward=64, history=True, motion=True)
    train(dataset, tmp_path / "h", history, TrainConfig(epochs=1, batch_size=64), progress=False)
    init = ["--init", str(tmp_path / "h" / "best.pt"), "--epochs", "1", "--batch-size", "64"]
    run = ["model", "train", str(dataset), "--out", str(tmp_path / "p"), "--route-prior"]
    result = CliRunner().invoke(app, [*run, *init, "--prior-only", "--learning-rate", "1e-2"])
    assert result.exit_code == 0, result.output
    before, after = load_model(tmp_path / "h" / "best.pt"), load_model(tmp_path / "p" / "best.pt")
    assert after.config.route and after.route_prior.linear.weight.abs().sum() > 0
    old, new = before.state_dict(), after.state_dict()
    embed = new.pop("embed.0.weight")
    assert torch.equal(embed[:, : before.config.input_width], old.pop("embed.0.weight"))
    assert not embed[:, before.config.input_width :].any()  # the route feeds the prior alone
    assert all(torch.equal(new[k], v) for k, v in old.items())
    result = CliRunner().invoke(app, [*run, "--prior-only", "--epochs", "1"])
    assert result.exit_code != 0 and "needs init and route_prior" in result.output
    ct = ["--prior-only", "--prior-groups", "ct,ct_endgame", "--out", str(tmp_path / "c")]
    result = CliRunner().invoke(app, [*run[:-3], "--route-prior", *init, *ct])
    assert result.exit_code == 0, result.output
    prior = load_model(tmp_path / "c" / "best.pt").route_prior.linear.weight
    assert not prior[:, :N_DIRECTIONS].any() and prior[:, N_DIRECTIONS:].abs().sum() > 0
    split = ["--prior-only", "--prior-groups", "ct,ct_defusing", "--out", str(tmp_path / "x")]
    result = CliRunner().invoke(app, [*run[:-3], "--route-prior", *init, *split])
    assert result.exit_code != 0 and "ct_defusing needs prior_defusing" in result.output
    result = CliRunner().invoke(app, [*run, *init, "--prior-groups", "ct,walls"])
    assert result.exit_code != 0 and "allowed: one or more of t, ct, ct_endgame" in result.output


def test_a_schema_3_checkpoint_warm_starts_with_the_living_counts_at_zero_weight(tmp_path):
    from model import features as F
    from model.train import save_checkpoint

    old = ModelConfig(layers=1, width=32, feed_forward=64, history=True, motion=True)
    old = MovementModel(dataclasses.replace(old, features=F.N_FEATURES_SCHEMA_3))
    save_checkpoint(tmp_path / "s3.pt", old, torch.optim.Adam(old.parameters()), [])
    state = torch.load(tmp_path / "s3.pt", weights_only=True)
    state["feature_schema"] = 3
    torch.save(state, tmp_path / "s3.pt")
    with pytest.raises(CheckpointError, match="feature schema 3"):
        load_model(tmp_path / "s3.pt")  # cannot run on today's tokens
    new = warm_start(tmp_path / "s3.pt")
    assert new.config.features == F.N_FEATURES == F.N_FEATURES_SCHEMA_3 + 2
    tokens = torch.randn(2, 10, new.config.input_width)
    alive = torch.ones(2, 10, dtype=torch.bool)
    n, k = F.N_FEATURES, F.N_FEATURES_SCHEMA_3
    schema_3 = torch.cat([tokens[..., :k], tokens[..., n : n + k], tokens[..., -3:]], dim=-1)
    assert torch.allclose(old(schema_3, alive), new(tokens, alive), atol=1e-5)
    assert torch.all(new.embed[0].weight[:, [k, k + 1, n + k, n + k + 1]] == 0)  # the counts


def test_a_warm_start_widens_the_feed_forward_and_answers_as_before(dataset, tmp_path):
    train(dataset, tmp_path / "small", TINY, TrainConfig(epochs=1, batch_size=64), progress=False)
    small = load_model(tmp_path / "small" / "best.pt")
    wide = warm_start(tmp_path / "small" / "best.pt", feed_forward=256)
    assert wide.config == dataclasses.replace(TINY, feed_forward=256)
    tokens = torch.randn(3, 10, TINY.input_width)
    alive = torch.rand(3, 10) > 0.3
    assert torch.allclose(small(tokens, alive), wide(tokens, alive), atol=1e-5)
    layer = wide.encoder.layers[0]
    assert torch.all(layer.linear2.weight[:, 64:] == 0)  # new units add nothing yet
    assert layer.linear1.weight[64:].abs().sum() > 0  # but get gradients
    with pytest.raises(CheckpointError, match="can widen it, not narrow it to 32"):
        warm_start(tmp_path / "small" / "best.pt", feed_forward=32)
    init = ["--init", str(tmp_path / "small" / "best.pt"), "--epochs", "1", "--batch-size", "64"]
    run = ["model", "train", str(dataset), "--out", str(tmp_path / "wide"), *init]
    result = CliRunner().invoke(app, [*run, "--feed-forward", "256", "--learning-rate", "1e-3"])
    assert result.exit_code == 0, result.output
    trained = load_model(tmp_path / "wide" / "best.pt")
    assert trained.config.feed_forward == 256
    assert trained.encoder.layers[0].linear2.weight[:, 64:].abs().sum() > 0  # the new units learn
    for option in (["--layers", "2"], ["--history"]):  # not silently ignored
        result = CliRunner().invoke(app, [*run, *option])
        assert result.exit_code == 2
        assert (
            "only --feed-forward (wider), --motion, --stood, --state-flags, --lead, --route"
            in result.output
        )


def test_cosine_schedule_warms_up_then_decays_to_its_floor():
    config = TrainConfig(learning_rate=1e-3, schedule="cosine", warmup_steps=10)
    rates = [config.rate(k, 110) for k in range(111)]
    assert rates[0] == pytest.approx(1e-4) and rates[9] == pytest.approx(1e-3)
    assert all(a >= b for a, b in zip(rates[9:], rates[10:], strict=False))  # decays
    assert rates[60] == pytest.approx(1e-3 * (0.05 + 0.95 * 0.5))  # half way
    assert rates[110] == pytest.approx(5e-5)
    assert TrainConfig().rate(500, 1000) == 4e-5  # SPEC: constant
    with pytest.raises(ValueError, match="schedule 'linear'; allowed: constant, cosine"):
        TrainConfig(schedule="linear")


def test_recipes_set_the_defaults_and_flags_override_them(dataset, tmp_path):
    import json

    result = CliRunner().invoke(
        app,
        ["model", "train", str(dataset), "--out", str(tmp_path / "r"), "--recipe", "cpu"]
        + ["--width", "32", "--epochs", "1", "--batch-size", "64", "--position-noise", "5"]
        + ["--endgame-weight", "3", "--noise-scope", "encoding"],
    )
    assert result.exit_code == 0, result.output
    run = json.loads((tmp_path / "r" / "run.json").read_text())
    assert run["model"]["layers"] == 1 and run["model"]["feed_forward"] == 256
    assert run["model"]["width"] == 32 and run["train"]["schedule"] == "cosine"
    assert run["train"]["position_noise"] == 5.0 and TrainConfig().position_noise == 20.0
    assert run["train"]["endgame_weight"] == 3.0 and TrainConfig().endgame_weight == 1.0
    assert run["train"]["noise_scope"] == "encoding" and TrainConfig().noise_scope == "all"
    with pytest.raises(ValueError, match="noise_scope 'route'; allowed: all, encoding"):
        TrainConfig(noise_scope="route")
    with pytest.raises(ValueError, match="position_noise must be >= 0 units, got -1"):
        TrainConfig(position_noise=-1)
    with pytest.raises(ValueError, match="endgame_weight must be > 0, got 0"):
        TrainConfig(endgame_weight=0)
    result = CliRunner().invoke(
        app, ["model", "train", str(dataset), "--out", "x", "--recipe", "gpu"]
    )
    assert result.exit_code == 2 and "unknown recipe 'gpu'; recipes: spec, cpu" in result.output


def test_model_evaluate_scores_a_checkpoint_on_any_split(dataset, tmp_path):
    import json

    train(dataset, tmp_path / "r", TINY, TrainConfig(epochs=1, batch_size=64), progress=False)
    ckpt = str(tmp_path / "r" / "best.pt")
    scores = {}
    for split in ("test", "all"):
        result = CliRunner().invoke(
            app, ["model", "evaluate", ckpt, str(dataset), "--split", split]
        )
        assert result.exit_code == 0, result.output
        scores[split] = json.loads(result.output)
    # the fixture's labels: the T stands still all along, CT0 runs most of the time
    assert 0.4 < scores["all"]["stand_still_share"] < 0.8
    assert scores["test"]["test_loss"] == pytest.approx(load_and_score(ckpt, dataset)["test_loss"])
    result = CliRunner().invoke(app, ["model", "evaluate", ckpt, str(dataset), "--split", "dev"])
    assert result.exit_code == 2 and "allowed: test, train, all" in result.output


def load_and_score(ckpt, dataset):
    from model.train import evaluate

    return evaluate(load_model(ckpt), dataset, 1024)


def test_data_parallel_training_matches_one_process(dust2, scripted, tmp_path, monkeypatch):
    """DDP with 2 CPU processes (gloo): each reads its own shards with half the batch, rank 0
    alone writes the run, the loss after an epoch is the one-process run's within noise, and
    the run resumes."""
    from model.data import store

    samples = curate(scripted, dust2)
    monkeypatch.setattr(store, "SHARD_SAMPLES", len(samples) * 2)  # 2 rounds per shard
    writer = DatasetWriter(tmp_path / "ds", source="test", split_seed=0, test_fraction=0.25)
    for i in range(16):
        writer.add(f"r{i}", samples)
    writer.close()
    config = TrainConfig(epochs=1, batch_size=64, learning_rate=3e-3)
    one = train(tmp_path / "ds", tmp_path / "one", TINY, config, progress=False)
    two = train(tmp_path / "ds", tmp_path / "two", TINY, config, progress=False, nproc=2)
    assert sorted(p.name for p in (tmp_path / "two").iterdir()) == sorted(
        p.name for p in (tmp_path / "one").iterdir()
    )  # one run folder, written once (by rank 0)
    assert two[0]["test_loss"] == pytest.approx(one[0]["test_loss"], rel=0.05)
    assert two[0]["train_loss"] == pytest.approx(one[0]["train_loss"], rel=0.05)
    resumed = train(
        tmp_path / "ds",
        tmp_path / "two",
        TINY,
        TrainConfig(epochs=2, batch_size=64),
        progress=False,
        nproc=2,
    )
    assert [r["epoch"] for r in resumed] == [1, 2] and resumed[0] == two[0]
    with pytest.raises(ValueError, match="does not split over 3"):
        train(tmp_path / "ds", tmp_path / "three", TINY, config, progress=False, nproc=3)


def test_the_route_is_appended_last_to_a_route_models_batches(dataset):
    from model import features as F
    from model.data.store import iterate_batches

    kw = dict(shuffle=False, history=True, lead=True)
    plain = next(iterate_batches(dataset, "train", 64, **kw))["tokens"]
    routed = next(iterate_batches(dataset, "train", 64, route=True, **kw))["tokens"]
    assert routed.shape[-1] == plain.shape[-1] + 2
    assert np.array_equal(routed[..., :-2], plain)
    norms = np.linalg.norm(routed[..., -2:], axis=-1)
    alive = plain[..., F.IDX_ALIVE] > 0.5
    assert np.all(norms[~alive] == 0) and np.mean(np.isclose(norms[alive], 1.0, atol=1e-4)) > 0.95


def test_endgame_weight_falls_on_samples_with_every_t_dead():
    from model.train import _weights

    alive = torch.ones(3, 10, dtype=torch.bool)
    alive[0, 5:] = False  # every T dead: the CTs' walk to the defuse
    alive[1, 5:9] = False  # one T left
    alive[2, :5] = False  # every CT dead
    none = dict.fromkeys(("bait", "follow", "push"), torch.zeros(3, 10, dtype=torch.bool))
    weights = _weights(alive, none, TrainConfig(endgame_weight=3.0))
    assert weights[:, 0].tolist() == [3.0, 1.0, 1.0] and (weights == weights[:, :1]).all()
    assert _weights(alive, none, TrainConfig()) is None  # the plain mean


def test_bait_follow_and_push_weights_fall_on_their_players_and_count_in_the_mean():
    from model.net import masked_cross_entropy
    from model.train import _weights

    alive = torch.ones(2, 10, dtype=torch.bool)
    alive[0, 5:] = False
    baiting = torch.zeros(2, 10, dtype=torch.bool)
    baiting[0, 1] = baiting[1, 3] = True
    following = torch.zeros(2, 10, dtype=torch.bool)
    following[0, 2] = following[1, 4] = True
    pushing = torch.zeros(2, 10, dtype=torch.bool)
    pushing[1, 0] = True
    rules = {"bait": baiting, "follow": following, "push": pushing}
    config = TrainConfig(endgame_weight=3.0, bait_weight=5.0, follow_weight=2.0, push_weight=4.0)
    weights = _weights(alive, rules, config)
    assert weights[0, 1] == 15.0 and weights[0, 0] == 3.0 and weights[1, 3] == 5.0
    assert weights[0, 2] == 6.0 and weights[1, 4] == 2.0 and weights[1, 0] == 4.0
    assert weights[1, 1] == 1.0
    logits = torch.randn(2, 10, 3, 97)
    labels = torch.randint(0, 97, (2, 10, 3))
    labels[1, 5:] = -1
    per = torch.nn.functional.cross_entropy(
        logits.reshape(-1, 97), labels.reshape(-1), ignore_index=-1, reduction="none"
    ).reshape(2, 10, 3)
    w = weights[..., None].expand(2, 10, 3) * (labels >= 0)
    expected = (per * w).sum() / w.sum()
    assert torch.isclose(masked_cross_entropy(logits, labels, weights), expected)
    with pytest.raises(ValueError, match="bait_weight must be > 0"):
        TrainConfig(bait_weight=0.0)
    with pytest.raises(ValueError, match="follow_weight must be > 0"):
        TrainConfig(follow_weight=-1.0)
    with pytest.raises(ValueError, match="push_weight must be > 0"):
        TrainConfig(push_weight=0.0)


def test_a_defusing_split_starts_as_the_endgame_group_and_learns_its_half(dataset, tmp_path):
    """--prior-defusing on a route-prior checkpoint: both halves of the CT endgame group
    start as its weights (the model answers as before, defuser or not), and with
    --prior-groups ct_endgame only the half without a defuser moves (the fixture's CT runs
    on alone after the T dies)."""
    from model.train import save_checkpoint

    flagged = ModelConfig(layers=1, width=32, feed_forward=64, history=True, route=True)
    flagged = dataclasses.replace(flagged, route_prior=True, state_flags=True)
    train(dataset, tmp_path / "f", flagged, TrainConfig(epochs=1, batch_size=64), progress=False)
    before = load_model(tmp_path / "f" / "best.pt")
    torch.nn.init.normal_(before.route_prior.linear.weight, std=1.0)
    save_checkpoint(tmp_path / "f" / "prior.pt", before, torch.optim.Adam(before.parameters()), [])
    after = warm_start(tmp_path / "f" / "prior.pt", prior_defusing=True)
    assert after.config == dataclasses.replace(flagged, prior_defusing=True)
    tokens, alive = torch.randn(2, 10, flagged.input_width), torch.rand(2, 10) > 0.3
    tokens[..., flagged.flag_column("defusing")] = (torch.rand(2, 10) > 0.5).float()
    assert torch.allclose(before(tokens, alive), after(tokens, alive), atol=1e-6)
    init = ["--init", str(tmp_path / "f" / "prior.pt"), "--epochs", "1", "--batch-size", "64"]
    run = ["model", "train", str(dataset), "--out", str(tmp_path / "d"), *init]
    split = ["--prior-defusing", "--prior-only", "--prior-groups", "ct_endgame"]
    result = CliRunner().invoke(app, [*run, *split, "--learning-rate", "1e-2"])
    assert result.exit_code == 0, result.output
    learned = load_model(tmp_path / "d" / "best.pt").route_prior.linear.weight
    start = after.route_prior.linear.weight
    endgame, defusing = (slice(k * N_DIRECTIONS, (k + 1) * N_DIRECTIONS) for k in (2, 3))
    assert torch.equal(learned[:, : 2 * N_DIRECTIONS], start[:, : 2 * N_DIRECTIONS])
    assert torch.equal(learned[:, defusing], start[:, defusing])
    assert not torch.equal(learned[:, endgame], start[:, endgame])
    with pytest.raises(ValueError, match="needs route_prior and state_flags"):
        ModelConfig(history=True, route=True, route_prior=True, prior_defusing=True)
