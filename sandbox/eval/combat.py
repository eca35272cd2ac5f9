"""Per-player and per-round combat statistics: lifetimes, shots per kill, round outcomes."""

from __future__ import annotations

import numpy as np

from simulator.constants import ROUND_TIME
from simulator.trace import Trace

from . import rounds


def lifetimes(trace: Trace, cap: float = ROUND_TIME) -> np.ndarray:
    """Seconds each player who starts alive stays alive (survivors: the whole trace), capped."""
    on = rounds.alive(trace)
    starts = on[0]
    dead = ~on[:, starts]
    died = dead.any(axis=0)
    last = np.where(died, dead.argmax(axis=0), trace.n_ticks - 1)
    return np.minimum(last / rounds.tick_rate(trace), cap)


def shots_per_kill(trace: Trace) -> np.ndarray:
    """Shots fired / kills made, for each player with at least one kill."""
    killed = np.bincount(rounds.kills(trace)[:, 1], minlength=len(trace.pi[0]))
    fired = rounds.shots(trace)
    return fired[killed > 0] / killed[killed > 0]


def round_length(trace: Trace) -> float:
    """Seconds from the trace start to the round's end (the last tick if it did not end)."""
    end = trace.result["end_tick"] if trace.result else trace.n_ticks - 1
    return end / rounds.tick_rate(trace)


def ct_won(trace: Trace) -> float:
    """1 for a CT win, 0 for a T win, NaN for a round without a result."""
    return float(trace.result["winner"] == "CT") if trace.result else float("nan")
