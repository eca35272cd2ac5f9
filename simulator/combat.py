"""Hitscan shooting: fire rate, magazine and reload, spread, recoil, hit groups, armor."""

from __future__ import annotations

import math

import numba
import numpy as np

from simulator.map._sight import ray_clear

from ._layout import (
    ALIVE,
    AMMO,
    ARMOR,
    B_FIRE,
    B_RELOAD,
    DUCK,
    EV_ELIMINATION,
    EV_HURT,
    EV_SHOOT,
    FIRE_INACC,
    HEALTH,
    HELMET,
    NEXT_FIRE,
    ON_GROUND,
    PITCH,
    PUNCH_PITCH,
    PUNCH_YAW,
    RELOAD_LEFT,
    SPRAY,
    TEAM,
    TICK,
    VX,
    VY,
    WEAPON,
    YAW,
    X,
    Y,
    Z,
)
from .constants import (
    DT,
    EYE_CROUCHED,
    EYE_STANDING,
    HALF_WIDTH,
    HEAD_RADIUS,
    NECK_LENGTH,
    TORSO_TOP_CROUCHED,
    TORSO_TOP_STANDING,
)
from .weapons import (
    W_AIR,
    W_ARMOR_PEN,
    W_CROUCH,
    W_DAMAGE,
    W_FIRE,
    W_HEAD,
    W_MAG,
    W_MOVE,
    W_RANGE,
    W_RECOIL_P,
    W_RECOIL_Y,
    W_RECOVERY,
    W_RELOAD,
    W_RPM,
    W_SPEED,
    W_SPREAD,
    W_STAND,
)

PUNCH_DECAY = 4.0  # 1/s: aim punch recovers exponentially between shots
SPRAY_RESET = 0.4  # s without firing before the recoil pattern starts over
MOVE_ACCURATE = 0.34  # fraction of max speed below which moving costs no accuracy


@numba.njit(cache=True)
def eye_position(pf, b, p):
    duck = pf[b, p, DUCK]
    return (
        pf[b, p, X],
        pf[b, p, Y],
        pf[b, p, Z] + EYE_STANDING + (EYE_CROUCHED - EYE_STANDING) * duck,
    )


@numba.njit(cache=True)
def view_direction(yaw_deg, pitch_deg):
    """Unit vector of a view; pitch > 0 looks down (Source convention)."""
    y, p = math.radians(yaw_deg), math.radians(pitch_deg)
    return math.cos(p) * math.cos(y), math.cos(p) * math.sin(y), -math.sin(p)


@numba.njit(cache=True)
def head_centre(pf, b, p):
    duck = pf[b, p, DUCK]
    top = TORSO_TOP_STANDING + (TORSO_TOP_CROUCHED - TORSO_TOP_STANDING) * duck
    dx, dy, dz = view_direction(pf[b, p, YAW], pf[b, p, PITCH])
    return (
        pf[b, p, X] + NECK_LENGTH * dx,
        pf[b, p, Y] + NECK_LENGTH * dy,
        pf[b, p, Z] + top + NECK_LENGTH * dz,
    )


@numba.njit(cache=True)
def _ray_sphere(ox, oy, oz, dx, dy, dz, cx, cy, cz, r):
    lx, ly, lz = cx - ox, cy - oy, cz - oz
    t = lx * dx + ly * dy + lz * dz
    d2 = lx * lx + ly * ly + lz * lz - t * t
    if t < 0.0 or d2 > r * r:
        return np.inf
    return t - math.sqrt(r * r - d2)


@numba.njit(cache=True)
def _ray_box(ox, oy, oz, dx, dy, dz, lo, hi):
    t0, t1 = 0.0, np.inf
    for o, d, a, c in ((ox, dx, lo[0], hi[0]), (oy, dy, lo[1], hi[1]), (oz, dz, lo[2], hi[2])):
        if abs(d) < 1e-12:
            if o < a or o > c:
                return np.inf
            continue
        ta, tb = (a - o) / d, (c - o) / d
        t0, t1 = max(t0, min(ta, tb)), min(t1, max(ta, tb))
    return t0 if t0 <= t1 else np.inf


@numba.njit(cache=True)
def hit_target(pf, b, q, ox, oy, oz, dx, dy, dz):
    """(distance, headshot) where the ray first meets player q: head sphere or body box."""
    hx, hy, hz = head_centre(pf, b, q)
    t_head = _ray_sphere(ox, oy, oz, dx, dy, dz, hx, hy, hz, HEAD_RADIUS)
    duck = pf[b, q, DUCK]
    top = TORSO_TOP_STANDING + (TORSO_TOP_CROUCHED - TORSO_TOP_STANDING) * duck
    lo = (pf[b, q, X] - HALF_WIDTH, pf[b, q, Y] - HALF_WIDTH, pf[b, q, Z])
    hi = (pf[b, q, X] + HALF_WIDTH, pf[b, q, Y] + HALF_WIDTH, pf[b, q, Z] + top)
    t_body = _ray_box(ox, oy, oz, dx, dy, dz, lo, hi)
    if t_head <= t_body:
        return t_head, True
    return t_body, False


@numba.njit(cache=True)
def inaccuracy(pf, pi, b, p, weapons):
    """Cone half-angle (radians) of the next shot: stance, movement, air, recent firing."""
    w = pi[b, p, WEAPON]
    duck = pf[b, p, DUCK]
    base = weapons[w, W_STAND] + (weapons[w, W_CROUCH] - weapons[w, W_STAND]) * duck
    if pi[b, p, ON_GROUND] == 0:
        base += weapons[w, W_AIR]
    else:
        speed = math.hypot(pf[b, p, VX], pf[b, p, VY])
        max_speed = weapons[w, W_SPEED]
        ramp = (speed - MOVE_ACCURATE * max_speed) / ((0.95 - MOVE_ACCURATE) * max_speed)
        base += weapons[w, W_MOVE] * min(max(ramp, 0.0), 1.0)
    return weapons[w, W_SPREAD] + base + pf[b, p, FIRE_INACC]


@numba.njit(cache=True)
def _armor_damage(damage, armor, helmet, headshot, penetration):
    """(health damage, armor used): CS's rule, armor absorbs half of what it stops."""
    if armor <= 0.0 or (headshot and not helmet):
        return damage, 0.0
    health = damage * penetration
    absorbed = (damage - health) * 0.5
    if absorbed > armor:
        absorbed = armor
        health = damage - armor * 2.0
    return health, absorbed


@numba.njit(cache=True)
def recover(pf, pi, b, p, weapons):
    """Per-tick recovery of aim punch and firing inaccuracy, and reload progress."""
    w = pi[b, p, WEAPON]
    decay = math.exp(-PUNCH_DECAY * DT)
    pf[b, p, PUNCH_PITCH] *= decay
    pf[b, p, PUNCH_YAW] *= decay
    pf[b, p, FIRE_INACC] *= math.exp(-DT / weapons[w, W_RECOVERY])
    if pf[b, p, RELOAD_LEFT] > 0.0:
        pf[b, p, RELOAD_LEFT] -= DT
        if pf[b, p, RELOAD_LEFT] <= 0.0:
            pf[b, p, RELOAD_LEFT] = 0.0
            pi[b, p, AMMO] = int(weapons[w, W_MAG])


@numba.njit(cache=True)
def fire(b, p, pf, pi, gi, buttons, rand, weapons, events, n_ev, sight):
    """Reload on request (or on an empty trigger pull), else fire if the weapon is ready.
    Returns the new event count."""
    w = pi[b, p, WEAPON]
    now = gi[b, TICK] * DT
    reloading = pf[b, p, RELOAD_LEFT] > 0.0
    wants_reload = (buttons & B_RELOAD) != 0 or ((buttons & B_FIRE) != 0 and pi[b, p, AMMO] == 0)
    if wants_reload and not reloading and pi[b, p, AMMO] < weapons[w, W_MAG]:
        pf[b, p, RELOAD_LEFT] = weapons[w, W_RELOAD]
        return n_ev
    if now - pf[b, p, NEXT_FIRE] > SPRAY_RESET:
        pi[b, p, SPRAY] = 0
    if (buttons & B_FIRE) == 0 or reloading or pi[b, p, AMMO] == 0 or now < pf[b, p, NEXT_FIRE]:
        return n_ev
    cone = inaccuracy(pf, pi, b, p, weapons)
    pi[b, p, AMMO] -= 1
    pf[b, p, NEXT_FIRE] = max(pf[b, p, NEXT_FIRE], now - DT) + 60.0 / weapons[w, W_RPM]
    shot = pi[b, p, SPRAY]
    pi[b, p, SPRAY] = shot + 1
    pf[b, p, FIRE_INACC] += weapons[w, W_FIRE]
    n_ev = _event(events, n_ev, EV_SHOOT, b, gi[b, TICK], p, -1, 0.0, 0, 0.0)
    _kick(pf, b, p, weapons[w, W_RECOIL_P], weapons[w, W_RECOIL_Y], shot)
    ox, oy, oz = eye_position(pf, b, p)
    dx, dy, dz = _shot_direction(pf, b, p, cone, rand[b, p, 0], rand[b, p, 1])
    target, dist, headshot = -1, np.inf, False
    for q in range(pf.shape[1]):
        if pi[b, q, ALIVE] == 1 and pi[b, q, TEAM] != pi[b, p, TEAM]:
            t, hs = hit_target(pf, b, q, ox, oy, oz, dx, dy, dz)
            if t < dist:
                target, dist, headshot = q, t, hs
    if target < 0:
        return n_ev
    eye = np.array([ox, oy, oz])
    hit = np.array([ox + dx * dist, oy + dy * dist, oz + dz * dist])
    if not ray_clear(eye, hit, *sight):
        return n_ev  # the wall takes the bullet
    return _hurt(b, p, target, dist, headshot, pf, pi, gi, weapons, events, n_ev)


@numba.njit(cache=True)
def _shot_direction(pf, b, p, cone, r_radius, r_angle):
    """View plus aim punch, turned by a random angle inside the inaccuracy cone."""
    yaw = pf[b, p, YAW] + pf[b, p, PUNCH_YAW]
    pitch = pf[b, p, PITCH] + pf[b, p, PUNCH_PITCH]
    dx, dy, dz = view_direction(yaw, pitch)
    rx, ry = math.sin(math.radians(yaw)), -math.cos(math.radians(yaw))  # right, horizontal
    ux, uy, uz = -dz * ry, dz * rx, dx * ry - dy * rx  # up = direction × right
    offset = math.tan(cone * r_radius)
    ca, sa = math.cos(2.0 * math.pi * r_angle), math.sin(2.0 * math.pi * r_angle)
    dx += offset * (ca * rx + sa * ux)
    dy += offset * (ca * ry + sa * uy)
    dz += offset * sa * uz
    norm = math.sqrt(dx * dx + dy * dy + dz * dz)
    return dx / norm, dy / norm, dz / norm


@numba.njit(cache=True)
def _kick(pf, b, p, pitch_kick, yaw_kick, shot):
    """The recoil pattern: the aim climbs for the first shots of a spray, then sways."""
    climb = 1.0 if shot < 8 else 0.3
    pf[b, p, PUNCH_PITCH] -= pitch_kick * climb
    if shot >= 4:
        pf[b, p, PUNCH_YAW] += yaw_kick * math.sin(0.7 * (shot - 4))


@numba.njit(cache=True)
def _hurt(b, p, q, dist, headshot, pf, pi, gi, weapons, events, n_ev):
    w = pi[b, p, WEAPON]
    damage = weapons[w, W_DAMAGE] * weapons[w, W_RANGE] ** (dist / 500.0)
    if headshot:
        damage *= weapons[w, W_HEAD]
    health_damage, absorbed = _armor_damage(
        damage, pf[b, q, ARMOR], pi[b, q, HELMET] == 1, headshot, weapons[w, W_ARMOR_PEN]
    )
    dealt = float(int(health_damage))  # CS applies whole hit points
    pf[b, q, ARMOR] = max(pf[b, q, ARMOR] - float(int(absorbed)), 0.0)
    pf[b, q, HEALTH] = max(pf[b, q, HEALTH] - dealt, 0.0)
    tick = gi[b, TICK]
    n_ev = _event(events, n_ev, EV_HURT, b, tick, p, q, dealt, int(headshot), pf[b, q, HEALTH])
    if pf[b, q, HEALTH] <= 0.0:
        pi[b, q, ALIVE] = 0
        n_ev = _event(events, n_ev, EV_ELIMINATION, b, tick, p, q, 0.0, int(headshot), 0.0)
    return n_ev


@numba.njit(cache=True)
def _event(events, n_ev, kind, b, tick, source, target, damage, headshot, health):
    if n_ev < events.shape[0]:
        row = events[n_ev]
        row[0], row[1], row[2], row[3] = kind, b, tick, source
        row[4], row[5], row[6], row[7] = target, damage, headshot, health
    return n_ev + 1
