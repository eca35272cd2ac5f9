"""Where players are (and kill from): team histograms on the radar grid and their exact EMD.

The dissertation draws positions into a 2400×2400 px radar buffer and reduces it 20×20, so a
cell covers 1/120 of the radar's width (~37.5 world units on de_dust2).
"""

from __future__ import annotations

from collections.abc import Sequence
from functools import lru_cache

import numpy as np
from scipy.spatial.distance import cdist

from simulator.map import Map
from simulator.trace import Trace

from . import rounds

GRID = 120  # cells per side
EMD_MAX_ITERATIONS = 10_000_000  # network simplex iterations: POT's default stops early here


def radar_cells(world: Map, xy: np.ndarray) -> np.ndarray:
    """Flat cell index (row * GRID + column) of world x, y; radar rows grow toward -y."""
    pixels, size = world.to_radar(xy), world.nav.radar_size
    col, row = pixels[..., 0] * GRID / size, pixels[..., 1] * GRID / size
    col, row = (np.clip(np.floor(c), 0, GRID - 1).astype(np.int64) for c in (col, row))
    return row * GRID + col


def emd(a: np.ndarray, b: np.ndarray) -> float:
    """Exact earth mover's distance in cell units between two grid histograms, each normalised
    to sum 1; NaN when either is empty. Only occupied cells enter the cost matrix."""
    ia, ib = np.flatnonzero(a > 0), np.flatnonzero(b > 0)
    if len(ia) == 0 or len(ib) == 0:
        return float("nan")
    cost = cdist(np.column_stack(np.divmod(ia, GRID)), np.column_stack(np.divmod(ib, GRID)))
    wa, wb = a[ia] / a[ia].sum(), b[ib] / b[ib].sum()
    import ot  # POT imports torch: only when an EMD is actually computed

    return float(ot.emd2(wa, wb, cost, numItermax=EMD_MAX_ITERATIONS))


PHASES = ("before", "after")  # the last T's death splits a round's ticks


def occupancy(traces: Sequence[Trace], world: Map, phase: str | None = None) -> np.ndarray:
    """(2, GRID * GRID) alive-player time per cell for CT and T (ticks weighted by their
    duration, so traces recorded at different rates pool fairly). phase: only the ticks
    while a T lives ("before") or once every T is dead ("after")."""
    out = np.zeros((2, GRID * GRID))
    for trace in traces:
        on = trace.alive
        if phase is not None:
            t_lives = rounds.team_alive(trace)[:, 1] > 0
            on = on & (t_lives if phase == "before" else ~t_lives)[:, None]
        team = np.broadcast_to(trace.teams, on.shape)[on]
        cells = radar_cells(world, trace.positions[on][:, :2])
        flat = team * GRID * GRID + cells
        dt = np.full(len(flat), 1.0 / trace.tick_rate)
        out += np.bincount(flat, dt, minlength=2 * GRID * GRID).reshape(2, -1)
    return out


def kill_locations(traces: Sequence[Trace], world: Map) -> np.ndarray:
    """(2, GRID * GRID) kills per cell of the killer's position, for CT and T killers."""
    out = np.zeros((2, GRID * GRID))
    for trace in traces:
        k = rounds.kills(trace)
        tick = np.minimum(k[:, 0], trace.n_ticks - 1)
        team = trace.teams[k[:, 1]]
        cells = radar_cells(world, trace.positions[tick, k[:, 1], :2])
        np.add.at(out, (team, cells), 1.0)
    return out


def team_emds(test: np.ndarray, reference: np.ndarray) -> tuple[float, float]:
    """(CT, T) EMDs between (2, cells) histograms; NaN for a team empty on either side."""
    return _team_emds(np.asarray(test, float).tobytes(), np.asarray(reference, float).tobytes())


@lru_cache(maxsize=8)
def _team_emds(test: bytes, reference: bytes) -> tuple[float, float]:
    # cached: the pooled and per-side occupancy metrics ask for the same pair, and one exact
    # EMD over 1430 rounds' cells takes seconds
    a, b = (np.frombuffer(h).reshape(2, -1) for h in (test, reference))
    return emd(a[0], b[0]), emd(a[1], b[1])


def team_emd(test: np.ndarray, reference: np.ndarray) -> float:
    """CT EMD + T EMD between (2, cells) histograms; NaN when a team is empty on either side."""
    return sum(team_emds(test, reference))
