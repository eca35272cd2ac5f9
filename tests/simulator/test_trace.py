"""Traces: lossless Parquet round trip, atomic writes, rejecting foreign or truncated files."""

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest

from simulator.trace import Trace, TraceError
from tests.simulator.test_api import scripted_round


@pytest.fixture(scope="module")
def trace(dust2):
    return scripted_round(dust2, 11, ticks=800).trace()


def test_round_trip_is_lossless(trace, tmp_path):
    path = tmp_path / "round.parquet"
    trace.save(path)
    back = Trace.load(path)
    for name in ("pf", "pi", "cf", "cb"):
        assert np.array_equal(getattr(trace, name), getattr(back, name)), name
    assert back.events == trace.events and back.result == trace.result
    assert back.meta == trace.meta and back.n_ticks == 801
    assert list(tmp_path.iterdir()) == [path]  # no temporary files left behind


def test_commands_line_up_with_the_states_they_produced(trace):
    # yaw at t+1 = yaw at t + the yaw delta applied at t (mod 360), for living players
    alive = trace.column("alive")[:-1] == 1
    expected = (trace.column("yaw")[:-1] + trace.column("yaw_delta")[:-1]) % 360
    assert np.allclose(trace.column("yaw")[1:][alive], expected[alive])


def test_truncated_and_foreign_files_are_rejected(trace, tmp_path):
    path = tmp_path / "round.parquet"
    trace.save(path)
    data = path.read_bytes()
    path.write_bytes(data[: len(data) // 2])
    with pytest.raises(TraceError, match="not a readable Parquet trace"):
        Trace.load(path)
    pq.write_table(pa.table({"a": [1, 2]}), path)
    with pytest.raises(TraceError, match="not an MLMove trace"):
        Trace.load(path)
    (tmp_path / "x.txt").write_text("hello")
    with pytest.raises(TraceError):
        Trace.load(tmp_path / "x.txt")
    with pytest.raises(KeyError, match="unknown trace column"):
        trace.column("nope")
