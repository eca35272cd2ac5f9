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


def test_named_columns_read_what_the_simulator_reports(dust2):
    """Each Parquet column name labels the state it holds (one field list, no parallel one)."""
    sim = scripted_round(dust2, 5, ticks=300)
    obs, trace = sim.observe(), sim.trace()
    last = trace.n_ticks - 1
    assert np.allclose(trace.positions[last], obs.position)
    assert np.allclose(trace.velocities[last], obs.velocity)
    assert np.allclose(trace.column("health")[last], obs.health)
    assert np.allclose(trace.column("armor")[last], obs.armor)
    assert np.allclose(trace.column("yaw")[last], obs.yaw)
    assert (trace.alive[last] == (obs.alive & obs.present)).all()
    assert (trace.present == obs.present).all()
    assert [("CT", "T")[t] for t in trace.teams[trace.present]] == [
        t for t, p in zip(obs.team, obs.present, strict=True) if p
    ]
    assert (trace.column("area")[last] == obs.area).all()


def test_the_round_start_and_frames_read_back(dust2, trace):
    start = trace.start
    assert start.bombsite in ("A", "B") and trace.tick_rate == 128
    assert np.allclose(start.bomb(dust2), trace.observation(0, dust2).bomb_position)
    assert trace.observation(0, dust2).bombsite == start.bombsite
    assert trace.observation(128, dust2).seconds_to_explosion == pytest.approx(start.time_left - 1)
    halves = trace.at_ticks(np.array([0.0, 0.5, 1.0]), 256)
    assert halves.tick_rate == 256 and halves.n_ticks == 3
    assert np.allclose(halves.positions[1], (trace.positions[0] + trace.positions[1]) / 2)
    assert halves.observation(2, dust2).tick == 1
    imported = Trace(
        dict(trace.meta, scenario={"bombsite": "B"}), trace.pf, trace.pi, trace.cf, trace.cb
    )
    assert imported.start.bomb_position is None
    assert np.allclose(imported.start.bomb(dust2)[:2], dust2.plant_position("B")[:2])
    with pytest.raises(TraceError, match="round start"):
        _ = Trace({}, trace.pf, trace.pi, trace.cf, trace.cb).start
