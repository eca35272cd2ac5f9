"""Traces -> dataset with push/save labels (hand-given, propagated by DTWADE, or simulator)."""

import copy
import json

from typer.testing import CliRunner

from model.data.importers import awpy_to_traces
from model.data.store import read_manifest
from sandbox.cli import app
from tests.model.test_import_awpy import match
from tests.simulator.test_api import scripted_round

runner = CliRunner()


def test_curate_labels_imported_rounds_and_keeps_simulator_rounds_push(dust2, tmp_path):
    traces = tmp_path / "traces"
    (real,) = awpy_to_traces(match())
    real.save(traces / "real-a.parquet")
    nearby = copy.deepcopy(real)
    nearby.column("y")[:] += 30.0  # the same round, 30 units to the side
    nearby.save(traces / "real-b.parquet")
    scripted_round(dust2, 2, ticks=600).trace().save(traces / "ours.parquet")
    labels = tmp_path / "labels.json"
    labels.write_text(json.dumps({"real-a": 0}))
    result = runner.invoke(
        app, ["data", "curate", str(traces), "--out", str(tmp_path / "ds"), "--labels", str(labels)]
    )
    assert result.exit_code == 0, result.output
    rounds = {r["id"]: r for r in read_manifest(tmp_path / "ds")["rounds"]}
    assert rounds["real-a"]["strategy"] == 0 and rounds["real-a"]["strategy_from"] == "hand"
    assert rounds["real-b"]["strategy"] == 0
    assert rounds["real-b"]["strategy_from"].startswith("dtwade real-a")
    assert rounds["ours"]["strategy"] == 1 and rounds["ours"]["strategy_from"] == "simulator"


def test_imported_rounds_without_any_label_are_refused(tmp_path):
    traces = tmp_path / "traces"
    (real,) = awpy_to_traces(match())
    real.save(traces / "real.parquet")
    result = runner.invoke(app, ["data", "curate", str(traces), "--out", str(tmp_path / "ds")])
    assert result.exit_code == 2 and "need at least one hand-given push/save label" in result.output
    result = runner.invoke(
        app, ["data", "curate", str(tmp_path / "none"), "--out", str(tmp_path / "ds")]
    )
    assert result.exit_code == 2 and "no traces" in result.output


def test_curation_holds_one_trace_in_memory_at_a_time(dust2, tmp_path, monkeypatch):
    import gc
    import weakref

    import model.data.build as build
    from simulator.trace import Trace

    for i in range(3):
        scripted_round(dust2, 2, ticks=200).trace().save(tmp_path / "traces" / f"r{i}.parquet")
    loaded, most = [], []
    real_load, real_curate = Trace.load, build.curate

    def load(path):
        trace = real_load(path)
        loaded.append(weakref.ref(trace))
        return trace

    def curate(trace, world, strategy):
        gc.collect()
        most.append(sum(ref() is not None for ref in loaded))
        return real_curate(trace, world, strategy)

    monkeypatch.setattr(build.Trace, "load", staticmethod(load))
    monkeypatch.setattr(build, "curate", curate)
    counts = build.build_dataset(tmp_path / "traces", tmp_path / "ds", dust2, {})
    assert counts["rounds"] == 3 and max(most) == 1
