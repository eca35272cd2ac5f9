"""Hand-made traces for the metric tests: players put at chosen points or named places."""

from __future__ import annotations

import numpy as np

from simulator.constants import PLAYER_SLOTS, SLOT_NAMES
from simulator.trace import Trace
from simulator.weapons import WEAPON_NAMES


def place_point(world, place: str) -> np.ndarray:
    """The centre of an area of `place` that the map locates back in that place."""
    for area in world.areas_of_place(place):
        centre = world.centres[area]
        if world.place_at(centre)[0] == place:
            return centre.copy()
    raise AssertionError(f"no area of {place} contains its own centre")


def make_trace(
    positions: np.ndarray,
    alive: np.ndarray,
    site: str = "A",
    events: list[dict] | None = None,
    result: dict | None = None,
    rate: int = 128,
    velocity: np.ndarray | None = None,
    weapon: str = "ak47",
    **extra: np.ndarray,
) -> Trace:
    """A trace from (T, 10, 3) positions and (T, 10) alive flags (and any other (T, 10) trace
    columns); slots alive at tick 0 are present, CT0-4 are team 0 and T0-4 team 1."""
    t = len(positions)
    alive = np.asarray(alive, dtype=np.int64)
    columns = {
        "x": positions[..., 0],
        "y": positions[..., 1],
        "z": positions[..., 2],
        "present": np.broadcast_to(alive[0], (t, PLAYER_SLOTS)),
        "alive": alive,
        "team": np.broadcast_to(np.repeat([0, 1], 5), (t, PLAYER_SLOTS)),
        "on_ground": np.ones((t, PLAYER_SLOTS), np.int64),
        "weapon": np.full((t, PLAYER_SLOTS), WEAPON_NAMES.index(weapon)),
    }
    if velocity is not None:
        columns.update(vx=velocity[..., 0], vy=velocity[..., 1])
    columns.update(extra)
    meta = {"map": "de_dust2", "tick_rate": rate, "scenario": {"bombsite": site}}
    return Trace.from_columns(meta, columns, events or [], result)


def at_places(world, ticks: list[dict[str, str]], site: str = "A") -> Trace:
    """One tick per dict of slot name -> place; the slots named at a tick are alive there,
    the others dead (a slot is present when named at the first tick)."""
    positions = np.zeros((len(ticks), PLAYER_SLOTS, 3))
    alive = np.zeros((len(ticks), PLAYER_SLOTS), dtype=np.int64)
    for t, named in enumerate(ticks):
        for name, place in named.items():
            s = SLOT_NAMES.index(name)
            positions[t, s], alive[t, s] = place_point(world, place), 1
    return make_trace(positions, alive, site)
