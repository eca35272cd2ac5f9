"""Corrupt inputs for the commands that read files: a one-line error and exit status 2, never
a traceback, and nothing written over what was there."""

import pytest
from typer.testing import CliRunner

from model.data.curate import curate
from model.data.store import DatasetError, DatasetWriter
from sandbox.cli import app
from simulator.scenario import BUNDLED_DIR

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


@pytest.fixture()
def broken(dust2, scripted, tmp_path):
    """One damaged file of every kind the commands read, a whole trace folder and dataset."""
    from sandbox.agents.learned import DEFAULT_CHECKPOINT

    writer = DatasetWriter(tmp_path / "dataset", source="test", test_fraction=0.5)
    for i in range(2):
        writer.add(f"r{i}", curate(scripted, dust2))
    writer.close()
    cut = '{"bombsite": "A", "players": ['
    (tmp_path / "bad.json").write_text(cut)
    (tmp_path / "scenarios").mkdir()
    (tmp_path / "scenarios" / "cut.json").write_text(cut)
    for folder in ("traces", "cut_traces"):
        (tmp_path / folder).mkdir()
        scripted.save(tmp_path / folder / "round.parquet")
    trace = tmp_path / "cut_traces" / "round.parquet"
    trace.write_bytes(trace.read_bytes()[: trace.stat().st_size // 2])
    (tmp_path / "bad.dem").write_bytes(b"HL2DEMO\0" + b"\x01" * 500)
    (tmp_path / "bad.hdf5").write_bytes(b"\x89HDF\r\n\x1a\n" + b"\0" * 100)
    (tmp_path / "cut.pt").write_bytes(DEFAULT_CHECKPOINT.read_bytes()[:1000])
    (tmp_path / "study").mkdir()
    (tmp_path / "study" / "study.json").write_text("{")
    return tmp_path


EVAL = ["eval", "--scenarios", "SHIPPED", "--agents", "rulemove", "--iterations", "1",
        "--workers", "1", "--max-seconds", "1", "--rollout-rounds", "0",
        "--out", "OUT/eval"]  # fmt: skip
# command (BROKEN: the broken files' folder, OUT: a fresh one, SHIPPED: the shipped scenarios) ->
# the file its error names
CORRUPT = {
    "scenarios check": (["scenarios", "check", "BROKEN/bad.json"], "JSON"),
    "scenarios import-csknow": (
        ["scenarios", "import-csknow", "BROKEN/bad.hdf5", "--out", "OUT/s"],
        "bad.hdf5",
    ),
    "eval --scenarios": ([*EVAL[:2], "BROKEN/scenarios", *EVAL[3:]], "cut.json"),
    "eval --reference": ([*EVAL, "--reference", "BROKEN/cut_traces"], "round.parquet"),
    "eval --latency": ([*EVAL, "--latency", "BROKEN/bad.json"], "bad.json"),
    "eval --agents checkpoint": ([*EVAL[:4], "m=mlmove@T/cut.pt", *EVAL[5:]], "cut.pt"),
    "data generate --starts": (
        ["data", "generate", "--rounds", "1", "--out", "OUT/g", "--starts", "BROKEN/scenarios"],
        "cut.json",
    ),
    "data dagger": (
        ["data", "dagger", "--checkpoint", "BROKEN/cut.pt", "--rounds", "1", "--out", "OUT/d"],
        "cut.pt",
    ),
    "data curate": (["data", "curate", "BROKEN/cut_traces", "--out", "OUT/c"], "round.parquet"),
    "data curate --labels": (
        ["data", "curate", "BROKEN/traces", "--out", "OUT/c", "--labels", "BROKEN/bad.json"],
        "bad.json",
    ),
    "data import-awpy": (["data", "import-awpy", "BROKEN/bad.json", "--out", "OUT/a"], "bad.json"),
    "data import-demo": (["data", "import-demo", "BROKEN/bad.dem", "--out", "OUT/m"], "bad.dem"),
    "model train --init": (
        ["model", "train", "BROKEN/dataset", "--out", "OUT/r", "--init", "BROKEN/cut.pt"],
        "cut.pt",
    ),
    "model package": (["model", "package", "BROKEN/cut.pt", "--out", "OUT/p.pt"], "cut.pt"),
    "model average": (
        ["model", "average", "BROKEN/cut.pt", "BROKEN/cut.pt", "--out", "OUT/a.pt"],
        "cut.pt",
    ),
    "study create": (
        [
            "study",
            "create",
            "--scenarios",
            "BROKEN/scenarios",
            "--agents",
            "rulemove",
            "--out",
            "OUT/st",
        ],
        "cut.json",
    ),
    "study serve": (["study", "serve", "BROKEN/study"], "study.json"),
    "study results": (["study", "results", "BROKEN/study", "--out", "OUT/sr"], "study.json"),
    "study invite": (["study", "invite", "BROKEN/study", "--count", "1"], "study.json"),
    "study export": (["study", "export", "BROKEN/study", "--out", "OUT/x.csv"], "study.json"),
    "scenarios from-trace": (
        ["scenarios", "from-trace", "BROKEN/cut_traces/round.parquet", "--out", "OUT/s.json"],
        "round.parquet",
    ),
}


@pytest.mark.parametrize("name", sorted(CORRUPT))
def test_every_command_names_the_broken_file_it_reads(name, broken, tmp_path_factory):
    args, named = CORRUPT[name]
    out = tmp_path_factory.mktemp("out")
    folders = {"BROKEN/": f"{broken}/", "OUT/": f"{out}/", "SHIPPED": str(BUNDLED_DIR)}
    for placeholder, folder in folders.items():
        args = [a.replace(placeholder, folder) for a in args]
    before = {p: p.read_bytes() for p in broken.rglob("*") if p.is_file()}
    one_line_error(runner.invoke(app, args), named)
    assert {p: p.read_bytes() for p in broken.rglob("*") if p.is_file()} == before
