"""Corrupt inputs for the commands that read files: a one-line error and exit status 2, never
a traceback, and nothing written over what was there."""

import pytest
from typer.testing import CliRunner

from model.data.curate import curate
from model.data.store import DatasetError, DatasetWriter
from sandbox.cli import app

runner = CliRunner()


@pytest.fixture()
def truncated(dust2, scripted, tmp_path):
    """A dataset of two shards, the second cut in half (a disk that lost its tail)."""
    import model.data.store as store

    samples = curate(scripted, dust2)
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(store, "SHARD_SAMPLES", len(samples))
        writer = DatasetWriter(tmp_path / "ds", source="test", test_fraction=0.5)
        for i in range(4):
            writer.add(f"r{i}", samples)
        writer.close()
    shard = sorted((tmp_path / "ds").glob("shard-*.npz"))[-1]
    shard.write_bytes(shard.read_bytes()[: shard.stat().st_size // 2])
    return tmp_path / "ds", shard


def one_line_error(result, *words) -> None:
    assert result.exit_code == 2, result.output
    assert "Traceback" not in result.output and result.output.startswith("error: ")
    assert result.output.count("\n") == 1  # one line
    assert all(w in result.output for w in words), result.output


def test_a_truncated_shard_is_named_by_every_reader(truncated, tmp_path):
    dataset, shard = truncated
    before = shard.read_bytes()
    one_line_error(
        runner.invoke(app, ["model", "train", str(dataset), "--out", str(tmp_path / "run")]),
        shard.name,
    )
    one_line_error(
        runner.invoke(app, ["data", "stats", str(dataset), "--out", str(tmp_path / "st")]),
        shard.name,
    )
    with pytest.raises(DatasetError, match=shard.name):  # data generate would resume over it
        DatasetWriter(dataset, source="test")
    assert shard.read_bytes() == before


def test_a_truncated_checkpoint_is_a_one_line_error(tmp_path):
    from sandbox.agents.learned import DEFAULT_CHECKPOINT

    bad = tmp_path / "cut.pt"
    bad.write_bytes(DEFAULT_CHECKPOINT.read_bytes()[:1000])
    one_line_error(
        runner.invoke(app, ["bench", "inference", "--checkpoint", str(bad), "--queries", "100"]),
        "cut.pt",
    )
    one_line_error(runner.invoke(app, ["model", "evaluate", str(bad), str(tmp_path)]), "cut.pt")
