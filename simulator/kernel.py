"""One tick of every game in a batch: movement, combat, defusing and the round rules."""

from __future__ import annotations

import math

import numba

from ._layout import (
    ALIVE,
    B_JUMP,
    B_USE,
    BOMB_X,
    BOMB_Y,
    BOMB_Z,
    DEFUSE_LEFT,
    DEFUSING,
    END_TICK,
    EXPLODE_TICK,
    FORWARD,
    KIT,
    ON_GROUND,
    OVER,
    PRESENT,
    REASON,
    REASON_DEFUSED,
    REASON_ELIMINATED,
    REASON_EXPLODED,
    SIDE,
    TEAM,
    TICK,
    VX,
    VY,
    WINNER,
    X,
    Y,
    Z,
)
from .combat import fire, recover
from .constants import DEFUSE_RANGE, DEFUSE_TIME_KIT, DEFUSE_TIME_NO_KIT, DT
from .physics import move_player


@numba.njit(cache=True)
def step_games(pf, pi, gf, gi, cf, cb, rand, events, weapons, loc, sight):
    """Advance every unfinished game by one tick; returns the number of events written."""
    n_ev = 0
    for b in range(pf.shape[0]):
        if gi[b, OVER] == 1:
            continue
        players = range(pf.shape[1])
        for p in players:
            if pi[b, p, ALIVE] == 1:
                move_player(b, p, pf, pi, cf, cb, weapons, loc)
        for p in players:
            if pi[b, p, ALIVE] == 1:
                recover(pf, pi, b, p, weapons)
                n_ev = fire(b, p, pf, pi, gi, cb[b, p], rand, weapons, events, n_ev, sight)
        defused = False
        for p in players:
            defused |= _defuse(b, p, pf, pi, gf, cf, cb)
        gi[b, TICK] += 1
        _end_round(b, pi, gi, defused)
    return n_ev


@numba.njit(cache=True)
def _defuse(b, p, pf, pi, gf, cf, cb):
    """Start, continue or interrupt player p's defuse; True when it completes this tick.
    Holding use near the bomb on the ground starts it; the defuser is rooted; releasing use,
    any movement key, jumping or dying interrupts it and loses the progress."""
    if pi[b, p, DEFUSING] == 0 and (pi[b, p, ALIVE] == 0 or pi[b, p, TEAM] != 0):
        return False
    dist = math.sqrt(
        (pf[b, p, X] - gf[b, BOMB_X]) ** 2
        + (pf[b, p, Y] - gf[b, BOMB_Y]) ** 2
        + (pf[b, p, Z] - gf[b, BOMB_Z]) ** 2
    )
    moving = cf[b, p, FORWARD] != 0.0 or cf[b, p, SIDE] != 0.0 or (cb[b, p] & B_JUMP) != 0
    holding = (cb[b, p] & B_USE) != 0 and pi[b, p, ON_GROUND] == 1 and dist <= DEFUSE_RANGE
    if pi[b, p, ALIVE] == 0 or not holding or moving:
        pi[b, p, DEFUSING] = 0
        pf[b, p, DEFUSE_LEFT] = 0.0
        return False
    if pi[b, p, DEFUSING] == 0:
        pi[b, p, DEFUSING] = 1
        pf[b, p, DEFUSE_LEFT] = DEFUSE_TIME_KIT if pi[b, p, KIT] == 1 else DEFUSE_TIME_NO_KIT
    pf[b, p, VX], pf[b, p, VY] = 0.0, 0.0
    pf[b, p, DEFUSE_LEFT] -= DT
    return pf[b, p, DEFUSE_LEFT] <= 1e-9


@numba.njit(cache=True)
def _end_round(b, pi, gi, defused):
    """Defuse (CT win) beats an explosion in the same tick; all CT dead is a T win.
    All T dead ends nothing: the CTs must still defuse."""
    ct_alive = False
    for p in range(pi.shape[1]):
        if pi[b, p, PRESENT] == 1 and pi[b, p, ALIVE] == 1 and pi[b, p, TEAM] == 0:
            ct_alive = True
    if defused:
        winner, reason = 0, REASON_DEFUSED
    elif gi[b, TICK] >= gi[b, EXPLODE_TICK]:
        winner, reason = 1, REASON_EXPLODED
    elif not ct_alive:
        winner, reason = 1, REASON_ELIMINATED
    else:
        return
    gi[b, OVER], gi[b, WINNER], gi[b, REASON], gi[b, END_TICK] = 1, winner, reason, gi[b, TICK]
