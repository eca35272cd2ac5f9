"""Per-round facts every metric reads from a trace: rate, site, who is alive where, kills."""

from __future__ import annotations

import numpy as np

from simulator.constants import PLAYER_SLOTS, SLOT_NAMES
from simulator.map import Map
from simulator.trace import Trace

OFFENSE, DEFENSE = 0, 1  # team indices: CT retakes the site, T defends it


def places(trace: Trace, world: Map) -> np.ndarray:
    """(T, 10) place index into world.places of each player's position, -1 off the named mesh."""
    area = world.area_at(trace.positions.reshape(-1, 3))
    place = np.where(area >= 0, world.nav.place[np.maximum(area, 0)], -1)
    return place.reshape(trace.n_ticks, -1)


def slot(name: str | None) -> int:
    """Slot index of a player name, -1 for none or a non-player source (the bomb, the world)."""
    return SLOT_NAMES.index(name) if name in SLOT_NAMES else -1


def kills(trace: Trace) -> np.ndarray:
    """(n, 2) int rows of (tick, killer slot) for each elimination by a player."""
    rows = [
        (int(e["tick"]), slot(e.get("source"))) for e in trace.events if e["kind"] == "elimination"
    ]
    rows = [r for r in rows if r[1] >= 0]
    return np.array(rows, dtype=np.int64).reshape(-1, 2)


def shots(trace: Trace) -> np.ndarray:
    """(10,) shots fired per slot."""
    fired = [slot(e.get("source")) for e in trace.events if e["kind"] == "shoot"]
    return np.bincount([s for s in fired if s >= 0], minlength=PLAYER_SLOTS)


def team_alive(trace: Trace) -> np.ndarray:
    """(T, 2) alive players of the offense and the defense at each tick."""
    on, team = trace.alive, trace.teams
    return np.stack([on[:, team == t].sum(axis=1) for t in (OFFENSE, DEFENSE)], axis=1)
