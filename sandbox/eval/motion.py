"""How players move, per team: the planar speeds of the living and the lengths of their stops.

Map occupancy says where players are; these say how they get there. A model that draws "wait
or go" afresh at every decision creeps at middle speeds and stops briefly where its teacher
runs or stands (MODEL_CARD.md, "What it still gets wrong"): its speeds and stops show it.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np

from model.data.labels import statures
from simulator.trace import Trace

from .rounds import DEFENSE, OFFENSE

STILL_SPEED = 10.0  # units/s: a living player slower than this stands (is in a stop)
STALL_SECONDS = 2.0  # a player pressing movement keys this long...
STALL_HEADWAY = 30.0  # ...that gets less than this far (units; a walk covers 250) is stalled
DECISION_SECONDS = 0.125  # the agents' think interval: stature switches are counted across it
TEAMS = (OFFENSE, DEFENSE)  # CT, T


def planar_speeds(trace: Trace) -> np.ndarray:
    """(T, 10) ground-plane speed of each slot in units/s."""
    v = trace.velocities
    return np.hypot(v[..., 0], v[..., 1])


def team_speeds(trace: Trace) -> list[np.ndarray]:
    """Per team, the planar speed of every living player at every sample."""
    speed, on = planar_speeds(trace), trace.alive
    return [speed[:, trace.teams == t][on[:, trace.teams == t]] for t in TEAMS]


def team_stops(trace: Trace) -> list[np.ndarray]:
    """Per team, the seconds of each stop: a run of samples in which a player is alive and
    standing (cut by death and by the end of the trace)."""
    still = trace.alive & (planar_speeds(trace) < STILL_SPEED)
    out = []
    for t in TEAMS:
        rows = np.pad(still[:, trace.teams == t].T, ((0, 0), (1, 1)))  # False around each player
        edges = np.diff(rows.astype(np.int8), axis=1)
        starts, ends = np.nonzero(edges == 1)[1], np.nonzero(edges == -1)[1]  # row-major: paired
        out.append((ends - starts) / trace.tick_rate)
    return out


def pooled(per_trace: Callable[[Trace], list[np.ndarray]], traces: Sequence[Trace]):
    """Per team, one function's arrays of every trace concatenated."""
    parts = [per_trace(trace) for trace in traces]
    return [np.concatenate([np.zeros(0), *(p[t] for p in parts)]) for t in TEAMS]


def still_shares(traces: Sequence[Trace]) -> np.ndarray:
    """(2,) per team: the share of living player time spent standing; NaN for a team with none."""
    speeds = pooled(team_speeds, traces)
    return np.array([np.mean(s < STILL_SPEED) if len(s) else np.nan for s in speeds])


def mean_stops(traces: Sequence[Trace]) -> np.ndarray:
    """(2,) per team: the mean length of a stop in seconds; NaN for a team that never stops."""
    stops = pooled(team_stops, traces)
    return np.array([np.mean(s) if len(s) else np.nan for s in stops])


def stalled(trace: Trace) -> np.ndarray:
    """(T, 10) bool: the player is alive and has pressed movement keys at every sample of the
    last STALL_SECONDS, but is less than STALL_HEADWAY from where it was at their start: it
    walks into a wall or jumps at a ledge. Imported games carry no keys: never stalled."""
    window = round(STALL_SECONDS * trace.tick_rate)
    out = np.zeros(trace.alive.shape, dtype=bool)
    if trace.n_ticks <= window:
        return out
    pressing = trace.alive & ((trace.column("forward") != 0) | (trace.column("side") != 0))
    count = np.cumsum(np.pad(pressing, ((1, 0), (0, 0))), axis=0)
    held = count[window + 1 :] - count[1:-window] == window  # every sample of (k - window, k]
    xy = trace.positions[..., :2]
    headway = np.linalg.norm(xy[window:] - xy[:-window], axis=-1)
    out[window:] = held & (headway < STALL_HEADWAY)
    return out


def stalled_seconds(traces: Sequence[Trace]) -> np.ndarray:
    """(2,) per team: stalled player-seconds per round (`stalled`); NaN without rounds."""
    if not traces:
        return np.full(2, np.nan)
    total = np.zeros(2)
    for trace in traces:
        stuck = stalled(trace)
        total += [stuck[:, trace.teams == t].sum() / trace.tick_rate for t in TEAMS]
    return total / len(traces)


def stature_switches(traces: Sequence[Trace]) -> np.ndarray:
    """(2,) per team: of the pairs of a living player's samples one decision apart at which it
    moves (STILL_SPEED or faster) both times, how many per 100 change stature (run, walk,
    crouch). The demonstrator draws once a round whether a player walks near enemies, so its
    players keep their stature; a model that draws it afresh each decision switches often.
    NaN for a team that never moves."""
    switched, pairs = np.zeros(2), np.zeros(2)
    for trace in traces:
        gap = max(round(DECISION_SECONDS * trace.tick_rate), 1)
        stature = statures(trace.column("walking") == 1, trace.column("duck") >= 0.5)
        moving = trace.alive & (planar_speeds(trace) >= STILL_SPEED)
        both = moving[gap:] & moving[:-gap]
        change = both & (stature[gap:] != stature[:-gap])
        for k, t in enumerate(TEAMS):
            pairs[k] += both[:, trace.teams == t].sum()
            switched[k] += change[:, trace.teams == t].sum()
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(pairs > 0, 100.0 * switched / pairs, np.nan)
