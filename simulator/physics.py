"""Source-like player movement on the nav mesh, compiled with numba (one player, one tick)."""

from __future__ import annotations

import math

import numba
import numpy as np

from simulator.map._locate import locate_point

from ._layout import (
    ALIVE,
    AREA,
    B_CROUCH,
    B_JUMP,
    B_WALK,
    DPITCH,
    DUCK,
    DYAW,
    FORWARD,
    ON_GROUND,
    PITCH,
    PREV_BUTTONS,
    SIDE,
    VX,
    VY,
    VZ,
    WALKING,
    WEAPON,
    YAW,
    X,
    Y,
    Z,
)
from .constants import (
    ACCELERATE,
    AIR_ACCELERATE,
    AIR_WISH_CAP,
    CROUCH_FACTOR,
    DT,
    DUCK_TIME,
    FRICTION,
    GRAVITY,
    HALF_WIDTH,
    HEIGHT_CROUCHED,
    HEIGHT_STANDING,
    JUMP_SPEED,
    STEP_HEIGHT,
    STOP_SPEED,
    WALK_FACTOR,
)
from .weapons import W_SPEED

# Sloped areas' floors are estimated from two corner heights and can be off by up to ~30
# units at the other corners, so stepping onto one allows that much more than a step.
SLOPE_STEP = 36.0


@numba.njit(cache=True)
def wish_velocity(yaw_deg, forward, side, max_speed):
    """World-frame wish direction and speed for forward/side move in -1..1 relative to yaw
    (side > 0 is to the right). Diagonal keys are normalised, as in Source."""
    f = min(max(forward, -1.0), 1.0)
    s = min(max(side, -1.0), 1.0)
    mag = math.hypot(f, s)
    if mag < 1e-9:
        return 0.0, 0.0, 0.0
    yaw = math.radians(yaw_deg)
    wx = math.cos(yaw) * f + math.sin(yaw) * s
    wy = math.sin(yaw) * f - math.cos(yaw) * s
    norm = math.hypot(wx, wy)
    return wx / norm, wy / norm, max_speed * min(mag, 1.0)


@numba.njit(cache=True)
def _accelerate(vx, vy, wx, wy, wish_speed, accel, rate_speed):
    """Source's Accelerate: gain up to wish_speed along the wish direction, at most
    accel × rate_speed per second. rate_speed is the unscaled wish speed: in the air Source
    caps only the target (at 30), and CS accelerates walking and crouching players at their
    running rate, so their stance speed is reached as quickly."""
    current = vx * wx + vy * wy
    add = wish_speed - current
    if add <= 0.0:
        return vx, vy
    gain = min(accel * DT * rate_speed, add)
    return vx + gain * wx, vy + gain * wy


@numba.vectorize(["float64(float64)"], cache=True)
def friction_speed(speed):
    """Ground speed after one tick of friction (a ufunc: movement labels apply it to arrays)."""
    if speed < 0.1:
        return 0.0
    return max(speed - max(speed, STOP_SPEED) * FRICTION * DT, 0.0)


@numba.njit(cache=True)
def _friction(vx, vy):
    speed = math.hypot(vx, vy)
    if speed < 0.1:
        return 0.0, 0.0
    new = friction_speed(speed)
    return vx * new / speed, vy * new / speed


@numba.njit(cache=True)
def _blocked_by_player(pf, pi, b, p, x, y, z, height):
    """Would player p at (x, y, z) overlap another alive player more than it does now?"""
    for o in range(pf.shape[1]):
        if o == p or pi[b, o, ALIVE] == 0:
            continue
        ox, oy, oz = pf[b, o, X], pf[b, o, Y], pf[b, o, Z]
        if abs(z - oz) >= height:
            continue
        gap_new = max(abs(x - ox), abs(y - oy))
        if gap_new < 2 * HALF_WIDTH:
            gap_now = max(abs(pf[b, p, X] - ox), abs(pf[b, p, Y] - oy))
            if gap_new <= gap_now:
                return True
    return False


@numba.njit(cache=True)
def _walkable(pf, pi, b, p, x, y, z, height, loc):
    """(ok, area, floor) for standing at (x, y) with feet at z: on a nav area whose floor is
    at most a step (SLOPE_STEP on sloped areas) above the feet, and clear of other players."""
    area, floor = locate_point(x, y, z, STEP_HEIGHT, True, *loc)
    if area < 0:
        return False, area, floor
    plane = loc[-2]
    sloped = abs(plane[area, 1]) + abs(plane[area, 2]) >= 1.0
    if floor > z + (SLOPE_STEP if sloped else STEP_HEIGHT):
        return False, area, floor
    if _blocked_by_player(pf, pi, b, p, x, y, z, height):
        return False, area, floor
    return True, area, floor


@numba.njit(cache=True)
def move_player(b, p, pf, pi, cf, cb, weapons, loc):
    """One tick of view, duck, acceleration, jump, gravity and collision for player p of game b."""
    buttons = cb[b, p]
    pf[b, p, YAW] = (pf[b, p, YAW] + cf[b, p, DYAW]) % 360.0
    pf[b, p, PITCH] = min(max(pf[b, p, PITCH] + cf[b, p, DPITCH], -89.0), 89.0)
    target = 1.0 if buttons & B_CROUCH else 0.0
    duck = pf[b, p, DUCK]
    duck += max(min(target - duck, DT / DUCK_TIME), -DT / DUCK_TIME)
    pf[b, p, DUCK] = duck
    walking = (buttons & B_WALK) != 0 and duck < 0.5
    pi[b, p, WALKING] = 1 if walking else 0
    factor = CROUCH_FACTOR if duck >= 0.5 else (WALK_FACTOR if walking else 1.0)
    max_speed = weapons[pi[b, p, WEAPON], W_SPEED]
    wx, wy, run = wish_velocity(pf[b, p, YAW], cf[b, p, FORWARD], cf[b, p, SIDE], max_speed)
    wish = run * factor
    vx, vy, vz = pf[b, p, VX], pf[b, p, VY], pf[b, p, VZ]
    on_ground = pi[b, p, ON_GROUND] == 1
    jump = (buttons & B_JUMP) != 0 and (pi[b, p, PREV_BUTTONS] & B_JUMP) == 0
    if on_ground and jump:
        on_ground = False
        vz = JUMP_SPEED
    if on_ground:
        vx, vy = _friction(vx, vy)
        vx, vy = _accelerate(vx, vy, wx, wy, wish, ACCELERATE, run)
    else:
        vx, vy = _accelerate(vx, vy, wx, wy, min(wish, AIR_WISH_CAP), AIR_ACCELERATE, wish)
    pi[b, p, PREV_BUTTONS] = buttons
    height = HEIGHT_CROUCHED + (HEIGHT_STANDING - HEIGHT_CROUCHED) * (1.0 - duck)
    _slide(b, p, pf, pi, vx, vy, vz, on_ground, height, loc)


@numba.njit(cache=True)
def _slide(b, p, pf, pi, vx, vy, vz, on_ground, height, loc):
    """Move by the velocity, sliding along mesh boundaries and players; then follow the floor
    (steps up to 18 units, drops off ledges) or fall under gravity and land."""
    x, y, z = pf[b, p, X], pf[b, p, Y], pf[b, p, Z]
    nx, ny = x + vx * DT, y + vy * DT
    ok, area, floor = _walkable(pf, pi, b, p, nx, ny, z, height, loc)
    if not ok:
        ok, area, floor = _walkable(pf, pi, b, p, nx, y, z, height, loc)
        if ok:
            ny, vy = y, 0.0
    if not ok:
        ok, area, floor = _walkable(pf, pi, b, p, x, ny, z, height, loc)
        if ok:
            nx, vx = x, 0.0
    if not ok:
        nx, ny, vx, vy = x, y, 0.0, 0.0
        area, floor = locate_point(x, y, z, STEP_HEIGHT, True, *loc)
    if on_ground and floor >= z - STEP_HEIGHT:
        z, vz = floor, 0.0
    else:
        on_ground = False
        vz -= GRAVITY * DT * 0.5
        z += vz * DT
        vz -= GRAVITY * DT * 0.5
        if not np.isnan(floor) and z <= floor:
            z, vz, on_ground = floor, 0.0, True
    pf[b, p, X], pf[b, p, Y], pf[b, p, Z] = nx, ny, z
    pf[b, p, VX], pf[b, p, VY], pf[b, p, VZ] = vx, vy, vz
    pi[b, p, ON_GROUND] = 1 if on_ground else 0
    box = loc[5]
    inside = area >= 0 and box[area, 0] <= nx <= box[area, 2] and box[area, 1] <= ny <= box[area, 3]
    if not inside:  # standing in a padded gap: report the area truly underfoot, if any
        exact = locate_point(nx, ny, z, STEP_HEIGHT, False, *loc)[0]
        area = exact if exact >= 0 else area
    pi[b, p, AREA] = area
