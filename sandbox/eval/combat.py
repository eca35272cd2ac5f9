"""Per-player and per-round combat statistics: lifetimes, shots per kill, round outcomes."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from simulator.constants import PLAYER_SLOTS, ROUND_TIME, SITE_NAMES
from simulator.trace import Trace

from . import rounds


def lifetimes(trace: Trace, cap: float = ROUND_TIME) -> np.ndarray:
    """Seconds each player who starts alive stays alive (survivors: the whole trace), capped."""
    on = trace.alive
    starts = on[0]
    dead = ~on[:, starts]
    died = dead.any(axis=0)
    last = np.where(died, dead.argmax(axis=0), trace.n_ticks - 1)
    return np.minimum(last / trace.tick_rate, cap)


def shots_per_kill(trace: Trace) -> np.ndarray:
    """Shots fired / kills made, for each player with at least one kill."""
    killed = np.bincount(rounds.kills(trace)[:, 1], minlength=PLAYER_SLOTS)
    fired = rounds.shots(trace)
    return fired[killed > 0] / killed[killed > 0]


def round_length(trace: Trace) -> float:
    """Seconds from the trace start to the round's end (the last tick if it did not end)."""
    end = trace.result["end_tick"] if trace.result else trace.n_ticks - 1
    return end / trace.tick_rate


def ct_won(trace: Trace) -> float:
    """1 for a CT win, 0 for a T win, NaN for a round without a result."""
    return float(trace.result["winner"] == "CT") if trace.result else float("nan")


def cleared_seconds(trace: Trace) -> float:
    """Seconds from the tick the last T dies (a CT alive) to the round's end: how long the CTs
    take to defuse once the site is clear (the round ends in the defuse or the explosion);
    NaN for a round in which a T lives to the end."""
    alive = rounds.team_alive(trace)
    clear = np.flatnonzero((alive[:, rounds.DEFENSE] == 0) & (alive[:, rounds.OFFENSE] > 0))
    if not len(clear):
        return float("nan")
    return max(round_length(trace) - clear[0] / trace.tick_rate, 0.0)


def site_cleared_seconds(traces: Sequence[Trace]) -> np.ndarray:
    """(sites,) mean cleared_seconds of the rounds at each bombsite (SITE_NAMES order); NaN for
    a site without a cleared round."""
    per_site = {site: [] for site in SITE_NAMES}
    for trace in traces:
        per_site[trace.start.bombsite].append(cleared_seconds(trace))
    return np.array([_nanmean(per_site[site]) for site in SITE_NAMES])


def first_site_time_share(traces: Sequence[Trace]) -> np.ndarray:
    """(2,) per team (CT, T): the share of its living time spent in rounds at the first
    bombsite (A). Pooled occupancy weighs each site's rounds by it, and the sites lie far apart
    on the radar, so a few percent of it moves much of the pooled EMD."""
    time = np.zeros((len(SITE_NAMES), 2))
    for trace in traces:
        time[SITE_NAMES.index(trace.start.bombsite)] += (
            rounds.team_alive(trace).sum(0) / trace.tick_rate
        )
    total = time.sum(0)
    return np.divide(time[0], total, out=np.full(2, np.nan), where=total > 0)


def _nanmean(values: list[float]) -> float:
    finite = [v for v in values if np.isfinite(v)]
    return float(np.mean(finite)) if finite else float("nan")
