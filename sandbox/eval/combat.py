"""Per-player and per-round combat statistics: lifetimes, shots per kill, round outcomes."""

from __future__ import annotations

import numpy as np

from simulator.constants import PLAYER_SLOTS, ROUND_TIME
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
