"""Weight averages of checkpoints: `mlmove model average`."""

import json

import pytest
import torch
from typer.testing import CliRunner

from model.average import average_checkpoints
from model.config import ModelConfig
from model.net import MovementModel
from model.train import CheckpointError, load_model, save_checkpoint
from sandbox.cli import app

TINY = ModelConfig(layers=1, width=32, feed_forward=64)


def _checkpoint(path, seed, config=TINY):
    torch.manual_seed(seed)
    model = MovementModel(config)
    save_checkpoint(path, model, torch.optim.SGD(model.parameters(), lr=0.1), [{"epoch": 1}])
    return model.state_dict()


def test_the_average_is_the_weighted_mean_of_every_weight(tmp_path):
    a = _checkpoint(tmp_path / "a.pt", 0)
    b = _checkpoint(tmp_path / "b.pt", 1)
    record = average_checkpoints([tmp_path / "a.pt", tmp_path / "b.pt"], tmp_path / "m.pt", [3, 1])
    assert record["weights"] == [0.75, 0.25]
    averaged = load_model(tmp_path / "m.pt").state_dict()
    assert averaged.keys() == a.keys()
    for name in a:
        assert torch.allclose(averaged[name], 0.75 * a[name] + 0.25 * b[name], atol=1e-6), name
    assert any(not torch.equal(averaged[n], a[n]) for n in a)  # the seeds' weights differ
    state = torch.load(tmp_path / "m.pt", weights_only=True)
    assert "optimizer" not in state and state["averaged_from"]["sources"][1].endswith("b.pt")


def test_averaging_refuses_other_architectures_and_bad_weights(tmp_path):
    _checkpoint(tmp_path / "a.pt", 0)
    _checkpoint(tmp_path / "wide.pt", 0, ModelConfig(layers=1, width=64, feed_forward=64))
    with pytest.raises(CheckpointError, match="wide.pt cannot be averaged"):
        average_checkpoints([tmp_path / "a.pt", tmp_path / "wide.pt"], tmp_path / "m.pt")
    with pytest.raises(ValueError, match="two or more"):
        average_checkpoints([tmp_path / "a.pt"], tmp_path / "m.pt")
    with pytest.raises(ValueError, match="≥ 0 with a positive sum"):
        average_checkpoints([tmp_path / "a.pt"] * 2, tmp_path / "m.pt", [1, -1])
    assert not (tmp_path / "m.pt").exists()


def test_average_command(tmp_path):
    a = _checkpoint(tmp_path / "a.pt", 0)
    b = _checkpoint(tmp_path / "b.pt", 1)
    paths = [str(tmp_path / "a.pt"), str(tmp_path / "b.pt")]
    result = CliRunner().invoke(app, ["model", "average", *paths, "--out", str(tmp_path / "m.pt")])
    assert result.exit_code == 0, result.output
    assert json.loads(result.output)["weights"] == [0.5, 0.5]
    name = next(iter(a))
    mean = (a[name] + b[name]) / 2
    assert torch.allclose(load_model(tmp_path / "m.pt").state_dict()[name], mean, atol=1e-6)
    bad = ["model", "average", *paths, "--out", str(tmp_path / "n.pt")]
    result = CliRunner().invoke(app, [*bad, "--weights", "1,x"])
    assert result.exit_code == 2 and "give numbers separated by commas" in result.output
    result = CliRunner().invoke(app, [*bad, "--weights", "1,2,3"])
    assert result.exit_code == 2 and "3 weights for 2 checkpoints" in result.output
    assert not (tmp_path / "n.pt").exists()
