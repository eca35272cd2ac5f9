"""Compiled loops of the team coordinator over the nav graph (per update they touch every
edge for every unseen enemy, which costs far more as numpy calls than as one loop)."""

from __future__ import annotations

import numba
import numpy as np

MAX_HOPS = 8  # several hops can open within one update


@numba.njit(cache=True)
def grow_possible(possible, arrival, enemies, src, dst, hop_time, visible, now):
    """Spread each enemy's possible areas (rows of possible/arrival, edited in place) along
    edges src -> dst it could have walked by `now`, never into `visible` areas. Every hop
    joins, at once, each area reached from the set as it stood before that hop."""
    n = possible.shape[1]
    first = np.empty(n)
    for e in enemies:
        for _ in range(MAX_HOPS):
            first[:] = np.inf
            joined = False
            for k in range(src.shape[0]):
                a, b = src[k], dst[k]
                if possible[e, a] and not possible[e, b] and not visible[b]:
                    reach = arrival[e, a] + hop_time[k]
                    if reach <= now and reach < first[b]:
                        first[b] = reach
                        joined = True
            if not joined:
                break
            for b in range(n):
                if first[b] < np.inf:
                    possible[e, b] = True
                    arrival[e, b] = first[b]
        for b in range(n):
            if visible[b]:
                possible[e, b] = False


@numba.njit(cache=True)
def touching(indptr, indices, flags):
    """out[i]: some neighbour j of area i (CSR rows) has flags[j]."""
    n = indptr.shape[0] - 1
    out = np.zeros(n, dtype=np.bool_)
    for i in range(n):
        for k in range(indptr[i], indptr[i + 1]):
            if flags[indices[k]]:
                out[i] = True
                break
    return out


@numba.njit(cache=True)
def nearest_from(distance, rows, cols):
    """out[j] = min over i in rows of distance[i, cols[j]] (inf when rows is empty)."""
    out = np.full(cols.shape[0], np.inf)
    for i in rows:
        for j in range(cols.shape[0]):
            d = distance[i, cols[j]]
            if d < out[j]:
                out[j] = d
    return out
