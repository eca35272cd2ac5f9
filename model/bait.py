"""The CTs' push and bait rules.

The push rule: a CT with a teammate close behind it pushes, so its start delay and its
waits at waypoints do not hold it (they would let the teammate catch up). The demonstrator
follows it by default (`DemonstratorConfig.push_spacing`).

The stalled-leader bait rule (off by default): a CT stands while the teammate just ahead of
it stalls.

One CT pushes, the one behind baits: it keeps its distance to the bomb over the pusher's
by standing whenever the pusher stops closing on the bomb (a start delay, a wait at a
waypoint, a stretch of its route that leads away) or is less than MIN_LEAD ahead, and
otherwise follows at the pusher's pace. The demonstrator acts on the rule; training can
weight the decisions it decides (`--bait-weight`). The rule reads only what the model's
input shows: each player's position and its straight-line distance to the bomb (the
bomb-distance feature), now and 125 ms before (the HISTORY pair).
"""

from __future__ import annotations

import numpy as np

DECISION = 0.125  # s: the span over which the rule reads how far the leader closed
STALLED_BELOW = 8.0  # units closed on the bomb in DECISION (64 units/s): the leader stalls
BAIT_SPACING = 300.0  # units: a teammate nearer the bomb by less than this leads the bait
MIN_LEAD = 200.0  # units: closer behind its leader than this, the bait stands even while it walks
TOGETHER = 1000.0  # units: only a teammate this close leads
CLEAR_OF_BOMB = 300.0  # units: nobody baits this close to the bomb (go and defuse)
PUSH_SPACING = 600.0  # units: the demonstrator's default; push_bait_spacing passes 30/30 seeds


def pushing(
    pos: np.ndarray, bomb: np.ndarray, alive: np.ndarray, is_t: np.ndarray, spacing: float
) -> np.ndarray:
    """(..., 10) bool: the alive CTs with an alive CT teammate less than spacing farther from
    the bomb (straight-line, as the bomb-distance feature) and within TOGETHER of them. pos
    (..., 10, 3) feet; bomb (..., 3) or (..., 10, 3); alive, is_t (..., 10) bool."""
    pos = np.asarray(pos, dtype=np.float64)
    ct = np.asarray(alive, bool) & ~np.asarray(is_t, bool)
    lead = _leads(pos, bomb_distances(pos, bomb), ct[..., :, None] & ct[..., None, :])
    return ct & (lead < spacing).any(axis=-2)  # lead[..., j, i]: i is ahead of j


def baiting(
    pos: np.ndarray, bomb: np.ndarray, closed: np.ndarray, alive: np.ndarray, is_t: np.ndarray
) -> np.ndarray:
    """(..., 10) bool: the alive CTs that stand under the rule. pos (..., 10, 3) feet; bomb
    (..., 3) or (..., 10, 3); closed (..., 10): units each player closed on the bomb over the
    last 125 ms; alive, is_t (..., 10) bool."""
    return decisions(pos, bomb, closed, alive, is_t)[0]


def decisions(
    pos: np.ndarray, bomb: np.ndarray, closed: np.ndarray, alive: np.ndarray, is_t: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """The CTs the rule decides for (farther than CLEAR_OF_BOMB, a teammate ahead within
    TOGETHER), split in two (..., 10) bool masks: those it makes stand (baiting) and those
    it lets walk (following). Arguments as baiting's."""
    pos = np.asarray(pos, dtype=np.float64)
    to_bomb = bomb_distances(pos, bomb)
    ct = np.asarray(alive, bool) & ~np.asarray(is_t, bool)
    lead = _leads(pos, to_bomb, ct[..., :, None] & ct[..., None, :])  # (..., bait, leader)
    stalled = np.asarray(closed)[..., None, :] < STALLED_BELOW
    leads = (lead < MIN_LEAD) | (stalled & (lead < BAIT_SPACING))
    decided = ct & (to_bomb > CLEAR_OF_BOMB) & np.isfinite(lead).any(axis=-1)
    stands = decided & leads.any(axis=-1)
    return stands, decided & ~stands


def teammate_ahead(
    pos: np.ndarray, to_bomb: np.ndarray, closed: np.ndarray, alive: np.ndarray, is_t: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Each player's nearest alive teammate ahead (nearer the bomb, within TOGETHER): (lead,
    what that teammate closed on the bomb over the last 125 ms), each (..., 10); inf and 0
    where there is none. The model's lead input (ModelConfig.lead) is these two, scaled."""
    alive, is_t = np.asarray(alive, bool), np.asarray(is_t, bool)
    mate = (is_t[..., :, None] == is_t[..., None, :]) & alive[..., None, :] & alive[..., :, None]
    lead = _leads(pos, to_bomb, mate)  # (..., player, teammate)
    nearest = np.argmin(lead, axis=-1)
    found = np.take_along_axis(lead, nearest[..., None], axis=-1)[..., 0]
    leader_closed = np.take_along_axis(
        np.broadcast_to(closed[..., None, :], lead.shape), nearest[..., None], axis=-1
    )[..., 0]
    return found, np.where(np.isfinite(found), leader_closed, 0.0)


def _leads(pos: np.ndarray, to_bomb: np.ndarray, pair: np.ndarray) -> np.ndarray:
    """(..., 10, 10) how much nearer the bomb player j is than player i, where (i, j) is a
    pair, j is ahead and within TOGETHER of i; inf elsewhere."""
    lead = to_bomb[..., :, None] - to_bomb[..., None, :]
    apart = np.linalg.norm(pos[..., :, None, :] - pos[..., None, :, :], axis=-1)
    return np.where(pair & (lead > 0) & (apart < TOGETHER), lead, np.inf)


def bomb_distances(pos: np.ndarray, bomb: np.ndarray) -> np.ndarray:
    """(..., 10) straight-line distance of each player's feet to the bomb (as the feature)."""
    bomb = np.asarray(bomb, dtype=np.float64)
    if bomb.ndim == np.ndim(pos) - 1:
        bomb = bomb[..., None, :]
    return np.linalg.norm(bomb - pos, axis=-1)
