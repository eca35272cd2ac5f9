"""Round similarity for push/save labelling (SPEC.md §7): KADE and DTWADE.

A round is given per team as trajectories (T, n, 3) sampled at a fixed rate, with each
player's position held after death ("dead players stay put"). Players are matched within
each team by the permutation minimising KADE, the mean distance over K = 11 evenly spaced
samples of each trajectory; KADE separates into a per-pair cost, so the optimal permutation
is an assignment problem (solved exactly). DTWADE is then the average per-step joint
displacement along the dynamic-time-warping path between the two rounds.
"""

from __future__ import annotations

import numba
import numpy as np
from scipy.optimize import linear_sum_assignment

K_SAMPLES = 11
Round = dict[str, np.ndarray]  # team -> (T, n, 3)


def hold_after_death(positions: np.ndarray, alive: np.ndarray) -> np.ndarray:
    """(T, n, 3) positions with every player frozen at their last living position."""
    out = positions.copy()
    for p in range(positions.shape[1]):
        living = np.flatnonzero(alive[:, p])
        if len(living):
            last = living[-1]
            out[last + 1 :, p] = positions[last, p]
    return out


def _k_samples(traj: np.ndarray) -> np.ndarray:
    idx = np.round(np.linspace(0, len(traj) - 1, K_SAMPLES)).astype(int)
    return traj[idx]  # (K, n, 3)


def match_players(a: Round, b: Round) -> tuple[dict[str, tuple[np.ndarray, np.ndarray]], float]:
    """Per team the matched player indices (rows of a, rows of b) minimising KADE, and the
    KADE of that matching (mean over matched pairs and the K samples)."""
    matching, total, pairs = {}, 0.0, 0
    for team in sorted(set(a) & set(b)):
        ka, kb = _k_samples(a[team]), _k_samples(b[team])
        if ka.shape[1] == 0 or kb.shape[1] == 0:
            continue
        cost = np.linalg.norm(ka[:, :, None] - kb[:, None, :], axis=-1).mean(axis=0)
        rows, cols = linear_sum_assignment(cost)
        matching[team] = (rows, cols)
        total += cost[rows, cols].sum()
        pairs += len(rows)
    if pairs == 0:
        raise ValueError("rounds share no team with players to compare")
    return matching, total / pairs


def kade(a: Round, b: Round) -> float:
    return match_players(a, b)[1]


def dtwade(a: Round, b: Round) -> float:
    """Average joint displacement along the DTW path, players matched by KADE."""
    matching, _ = match_players(a, b)
    ja = np.concatenate([a[t][:, rows] for t, (rows, _) in matching.items()], axis=1)
    jb = np.concatenate([b[t][:, cols] for t, (_, cols) in matching.items()], axis=1)
    step = np.linalg.norm(ja[:, None] - jb[None], axis=-1).mean(axis=-1)  # (Ta, Tb)
    return _dtw_average(step)


@numba.njit(cache=True)
def _dtw_average(cost: np.ndarray) -> float:
    """Mean cost along the minimum-total-cost monotone path from (0, 0) to the end."""
    n, m = cost.shape
    total = np.full((n + 1, m + 1), np.inf)
    length = np.zeros((n + 1, m + 1))
    total[0, 0] = 0.0
    for i in range(1, n + 1):
        for j in range(1, m + 1):
            best, steps = total[i - 1, j - 1], length[i - 1, j - 1]
            if total[i - 1, j] < best:
                best, steps = total[i - 1, j], length[i - 1, j]
            if total[i, j - 1] < best:
                best, steps = total[i, j - 1], length[i, j - 1]
            total[i, j] = best + cost[i - 1, j - 1]
            length[i, j] = steps + 1
    return total[n, m] / length[n, m]


def propagate_labels(unlabeled: dict[str, Round], labeled: dict[str, tuple[Round, int]]) -> dict:
    """Each unlabeled round takes the push (1) / save (0) value of its nearest labeled round
    under DTWADE: {round id: (value, nearest labeled id, distance)}."""
    if not labeled:
        raise ValueError("need at least one hand-labelled round")
    out = {}
    for rid, rnd in unlabeled.items():
        dist = {lid: dtwade(rnd, ref) for lid, (ref, _) in labeled.items()}
        nearest = min(dist, key=dist.get)
        out[rid] = (labeled[nearest][1], nearest, dist[nearest])
    return out


def round_from_trace(trace) -> Round:
    """A trace's players as 16 Hz trajectories per team, held in place after death."""
    step = max(trace.tick_rate // 16, 1)
    alive = trace.alive[::step]
    present, team = trace.present, trace.teams
    held = hold_after_death(trace.positions[::step], alive)
    return {"CT": held[:, present & (team == 0)], "T": held[:, present & (team == 1)]}
