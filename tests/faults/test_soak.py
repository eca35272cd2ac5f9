"""Two minutes of `mlmove bench soak` (the README quotes the 60-minute run): viewers joining
and leaving, humans taking a player and letting go (some flooding), edits; no errors, no memory
growth, ticks on time."""

import pytest

from sandbox.bench.soak import bench_soak


@pytest.mark.slow
def test_two_minutes_of_traffic_leave_no_errors_and_no_leak():
    result = bench_soak(minutes=2.0)
    assert result["errors"] == 0, result["first_errors"]
    assert result["rss_growth_percent"] < 10.0, result
    assert result["p99_tick_lag_ms"] <= 20.0, result  # the worst is the 60-minute run's figure
    assert result["cycles"] >= 10 and result["edits"] >= 5  # the traffic really ran
