"""Lifetimes, shots per kill and round outcomes."""

import numpy as np
import pytest

from sandbox.eval import METRICS, MetricOptions
from sandbox.eval.combat import cleared_seconds, lifetimes, shots_per_kill

from .builders import make_trace


def dying_at(seconds: list[float], length: float = 45.0, rate: int = 16):
    """CT0.. die at the given times (None: survive) in a round of `length` seconds."""
    ticks = int(length * rate) + 1
    alive = np.zeros((ticks, 10), np.int64)
    for s, t in enumerate(seconds):
        alive[: ticks if t is None else int(t * rate), s] = 1
    return make_trace(np.zeros((ticks, 10, 3)), alive, rate=rate)


def test_lifetimes_end_at_death_and_are_capped():
    trace = dying_at([1.0, 2.5, None])
    np.testing.assert_allclose(lifetimes(trace), [1.0, 2.5, 40.0])
    np.testing.assert_allclose(lifetimes(trace, cap=2.0), [1.0, 2.0, 2.0])


def test_lifetime_wasserstein_of_a_shifted_sample_is_the_shift(dust2):
    options = MetricOptions(dust2)
    reference = [dying_at([1.0, 2.0, 3.0]), dying_at([8.0])]
    test = [dying_at([1.5, 2.5, 3.5]), dying_at([8.5])]
    result = METRICS["lifetime_wasserstein"](test, reference, options)
    assert float(result.value) == pytest.approx(0.5) and bool(result.valid)


def shooting_round(shots: dict[str, int], kills: list[tuple[str, str]]):
    trace = dying_at([None] * 5)
    trace.events = [
        {"kind": "shoot", "tick": 1, "source": s} for s, n in shots.items() for _ in range(n)
    ]
    trace.events += [{"kind": "elimination", "tick": 2, "source": a, "target": b} for a, b in kills]
    return trace


def test_shots_per_kill_counts_players_with_a_kill():
    trace = shooting_round(
        {"CT0": 6, "CT1": 4, "T0": 3}, [("CT0", "T0"), ("CT0", "T1"), ("T0", "CT2")]
    )
    np.testing.assert_allclose(shots_per_kill(trace), [3.0, 3.0])  # CT0: 6 / 2, T0: 3 / 1


def test_shots_per_kill_wasserstein_of_a_shifted_sample(dust2):
    reference = [shooting_round({"CT0": 2, "T0": 4}, [("CT0", "T0"), ("T0", "CT1")])]
    test = [shooting_round({"CT0": 3, "T0": 5}, [("CT0", "T0"), ("T0", "CT1")])]
    result = METRICS["shots_per_kill_wasserstein"](test, reference, MetricOptions(dust2))
    assert float(result.value) == pytest.approx(1.0)
    nobody = [shooting_round({"CT0": 3}, [])]
    assert not METRICS["shots_per_kill_wasserstein"](nobody, reference, MetricOptions(dust2)).valid


def test_outcomes_per_round(dust2):
    won = dying_at([None])
    won.result = {"winner": "CT", "reason": "bomb_defused", "end_tick": 160}
    lost = shooting_round({}, [("T0", "CT0"), ("T1", "CT1")])
    lost.result = {"winner": "T", "reason": "offense_eliminated", "end_tick": 320}
    unfinished = dying_at([None], length=3.0)
    traces, options = [won, lost, unfinished], MetricOptions(dust2)
    win = METRICS["ct_win"](traces, [], options)
    assert win.value[:2].tolist() == [1.0, 0.0] and win.valid.tolist() == [True, True, False]
    assert METRICS["round_length"](traces, [], options).value.tolist() == [10.0, 20.0, 3.0]
    assert METRICS["kills_per_round"](traces, [], options).value.tolist() == [0.0, 2.0, 0.0]


def cleared_round(site: str, t_deaths: list[float], length: float, rate: int = 16):
    """CT0 survives a round of `length` s at `site`; T0.. die at the given times (None: live)."""
    ticks = int(length * rate) + 1
    alive = np.zeros((ticks, 10), np.int64)
    alive[:, 0] = 1
    for s, t in enumerate(t_deaths):
        alive[: ticks if t is None else int(t * rate), 5 + s] = 1
    result = {"winner": "CT", "reason": "bomb_defused", "end_tick": ticks - 1}
    return make_trace(np.zeros((ticks, 10, 3)), alive, site=site, result=result, rate=rate)


def test_cleared_seconds_run_from_the_last_t_death_to_the_end(dust2):
    rounds = [
        cleared_round("A", [2.0, 4.0], 10.0),  # cleared at 4 s: 6 s to the end
        cleared_round("A", [3.0], 5.0),  # 2 s
        cleared_round("A", [1.0, None], 20.0),  # a T lives: not a cleared round
    ]
    assert np.isnan(cleared_seconds(rounds[2]))
    result = METRICS["cleared_seconds"](rounds, rounds, MetricOptions(dust2))
    assert result.value[0] == pytest.approx(4.0)  # the mean of 6 and 2
    assert result.valid.tolist() == [True, False]  # no B round


def test_site_time_share_weighs_the_sites_by_living_time(dust2):
    a = cleared_round("A", [None], 3.0)  # CT0 and T0 alive 3 s
    b = cleared_round("B", [1.0], 9.0)  # CT0 alive 9 s, T0 1 s
    result = METRICS["site_time_share"]([a, b], [a], MetricOptions(dust2))
    np.testing.assert_allclose(result.value, [3 / 12, 3 / 4], atol=0.02)
