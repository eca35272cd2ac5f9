"""Benchmarks behind `mlmove bench ...`: each returns a dict that the CLI prints as JSON."""

from __future__ import annotations

import time
from collections.abc import Callable

import numba
import numpy as np

from simulator.map import load_map


def _median_us(fn: Callable[[], object], repeats: int) -> float:
    fn()  # compile / warm caches outside the timing
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return float(np.median(times) * 1e6)


def bench_map(seed: int = 0, repeats: int = 2000) -> dict[str, float]:
    """Point -> area for 10 points, and line of sight for the 45 pairs of 10 players, on one
    thread. The players stand in one area and nine random areas it sees, so most rays are
    clear and traced to the end (the slow case)."""
    numba.set_num_threads(1)
    t0 = time.perf_counter()
    m = load_map()
    load_s = time.perf_counter() - t0
    rng = np.random.default_rng(seed)
    source = int(np.argmax(m.pvs.sum(axis=1)))
    seen = rng.choice(m.visible_areas(source), size=9, replace=False)
    players = m.eyes[np.r_[source, seen]]
    feet = players - [0.0, 0.0, 64.0]
    i, j = np.triu_indices(10, 1)
    a, b = players[i], players[j]
    visible = m.line_of_sight(a, b)
    return {
        "point_to_area_us": _median_us(lambda: m.area_at(feet), repeats),
        "nearest_area_us": _median_us(lambda: m.nearest_area(feet + [0, 0, 500.0]), repeats),
        "los_45_pairs_ms": _median_us(lambda: m.line_of_sight(a, b), repeats) / 1e3,
        "los_45_pairs_visible": int(visible.sum()),
        "map_load_s": load_s,
        "threads": 1,
    }
