"""Movement style: living players' speeds, the share of time they stand, their stops."""

import numpy as np
import pytest

from sandbox.eval import METRICS, MetricOptions
from sandbox.eval.motion import STALL_SECONDS, stalled, team_speeds, team_stops

from .builders import make_trace

RATE = 16


def moving(speeds: dict[int, list[tuple[int, int, float]]], ticks: int = 32, dies=None):
    """A trace where slot s moves along +x at v over ticks [a, b) for each (a, b, v) of
    speeds[s] and stands otherwise; dies: slot -> tick it dies at."""
    velocity = np.zeros((ticks, 10, 3))
    for s, spans in speeds.items():
        for a, b, v in spans:
            velocity[a:b, s, 0] = v
    alive = np.ones((ticks, 10), np.int64)
    for s, t in (dies or {}).items():
        alive[t:, s] = 0
    return make_trace(np.zeros((ticks, 10, 3)), alive, rate=RATE, velocity=velocity)


def test_stops_end_where_a_player_moves_or_dies_and_split_by_team():
    trace = moving({0: [(8, 16, 250.0)], 5: [(0, 32, 100.0)]}, dies={1: 4})
    ct, t = team_stops(trace)
    # CT0 stands 0.5 s, runs, stands 1 s; CT1 stands until it dies at 0.25 s; CT2-4 all 2 s
    np.testing.assert_allclose(sorted(ct), [0.25, 0.5, 1.0, 2.0, 2.0, 2.0])
    np.testing.assert_allclose(t, [2.0] * 4)  # T0 never stops
    ct_speeds, t_speeds = team_speeds(trace)
    assert len(ct_speeds) == 32 * 5 - 28 and len(t_speeds) == 32 * 5  # the dead have no speed
    assert np.count_nonzero(t_speeds == 100.0) == 32


def test_speed_distance_is_the_shift_of_each_team_summed(dust2):
    options = MetricOptions(dust2)
    everyone = range(10)
    reference = [moving({s: [(0, 32, 100.0)] for s in everyone})]
    test = [moving({s: [(0, 32, 150.0 if s < 5 else 120.0)] for s in everyone})]
    result = METRICS["speed_wasserstein"](test, reference, options)
    assert float(result.value) == pytest.approx(50.0 + 20.0) and bool(result.valid)
    assert float(METRICS["speed_wasserstein"](reference, reference, options).value) == 0.0
    no_ts = moving({}, dies={s: 0 for s in range(5, 10)})
    assert not bool(METRICS["speed_wasserstein"]([no_ts], reference, options).valid)


def test_standing_share_and_mean_stop_per_team(dust2):
    options = MetricOptions(dust2)
    traces = [moving({0: [(8, 16, 250.0)], 5: [(0, 32, 100.0)]}), moving({})]
    share = METRICS["still_share"](traces, traces, options)
    np.testing.assert_allclose(share.value, [(320 - 8) / 320, (320 - 32) / 320])
    stop = METRICS["stop_seconds"](traces, traces, options)
    np.testing.assert_allclose(stop.value, [(0.5 + 1.0 + 2.0 * 9) / 11, 2.0])


def test_a_player_pressing_keys_without_getting_anywhere_is_stalled(dust2):
    """CT0 presses forward at a wall for 3 s; CT1 presses and walks; CT2 stands without
    pressing; T0 presses while jittering in place, then dies. 16 Hz samples."""
    ticks = 48
    positions = np.zeros((ticks, 10, 3))
    positions[:, 1, 0] = np.arange(ticks) * 250.0 / RATE  # CT1 walks at 250 units/s
    positions[::2, 5, 0] = 10.0  # T0 jumps 10 units back and forth
    alive = np.ones((ticks, 10), np.int64)
    alive[40:, 5] = 0
    trace = make_trace(positions, alive, rate=RATE)
    forward = trace.column("forward")
    forward[:, [0, 1, 5]] = 1.0
    stuck = stalled(trace)
    window = round(STALL_SECONDS * RATE)
    assert not stuck[:window].any()  # not yet pressing for a whole window
    assert stuck[window:, 0].all() and not stuck[:, [1, 2]].any()
    assert stuck[window:40, 5].all() and not stuck[40:, 5].any()
    seconds = METRICS["stalled_seconds"]([trace], [trace], MetricOptions(dust2)).value
    np.testing.assert_allclose(seconds, [(ticks - window) / RATE, (40 - window) / RATE])


def test_stature_switches_count_changes_between_moving_decisions_per_team(dust2):
    """At 16 Hz a decision is two samples. CT0 runs 1 s then walks 1 s (one change, at the
    decisions that straddle it); CT1 walks throughout; CT2 alternates walk and run every
    decision; T0 walks, stands, then runs (no moving pair across the stop); the rest stand."""
    ticks = 32
    velocity = np.zeros((ticks, 10, 3))
    velocity[:, [0, 1, 2], 0] = 200.0
    velocity[:10, 5, 0] = velocity[22:, 5, 0] = 200.0
    walking = np.zeros((ticks, 10), np.int64)
    walking[16:, 0] = walking[:, 1] = walking[:10, 5] = 1
    walking[(np.arange(ticks) // 2) % 2 == 1, 2] = 1
    alive = np.ones((ticks, 10), np.int64)
    trace = make_trace(
        np.zeros((ticks, 10, 3)), alive, rate=RATE, velocity=velocity, walking=walking
    )
    switches = METRICS["stature_switches"]([trace], [trace], MetricOptions(dust2)).value
    pairs = ticks - 2  # per moving CT: samples two apart
    ct_changes = 2 + 0 + pairs  # CT0 across its change, CT1 never, CT2 at every pair
    np.testing.assert_allclose(switches, [100 * ct_changes / (3 * pairs), 0.0])
