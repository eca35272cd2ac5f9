"""Movement labels inferred from recorded positions and velocities (SPEC.md §4).

Logs record no keys, so our traces and real games are labelled the same way: the movement
class at each 16 Hz sample from the velocity at that sample, and the labels 125 ms and
250 ms later are those of the later samples.

Ours, not SPEC §4's: a player on the ground whose velocity changed over the last tick exactly
as friction alone changes it has released its keys, whatever its speed, and is labelled
"stand still". By speed alone a stop shows only once friction has brought a running player
under 10% of its speed, about 0.35 s after the keys were let go: the t + 125 ms label of the
decision to stop said "keep running", so a model acting on it never began a stop at speed.
"""

from __future__ import annotations

import numpy as np

from model.movement import CROUCH, N_CLASSES, RUN, STAND_STILL, WALK, decode, direction_bin, encode
from simulator.constants import CROUCH_FACTOR, TICK_RATE, WALK_FACTOR
from simulator.physics import friction_speed
from simulator.trace import Trace
from simulator.weapons import W_SPEED, WEAPON_TABLE

SAMPLE_RATE = 16  # Hz: samples are taken every tick_rate / 16 ticks
HORIZONS = (0, 2, 4)  # samples ahead: t, t + 125 ms, t + 250 ms
MOVING_FRACTION = 0.1  # of the stature's max speed
AIRBORNE_MOVING = 3.0  # u/s
JUMP_VZ = 10.0  # u/s: a jump when vertical velocity exceeds this ...
JUMP_WINDOW = 0.25  # s: ... within this long after the sample
MISSING = -1
STANCE_FACTORS = (1.0, WALK_FACTOR, CROUCH_FACTOR)  # of the max speed, indexed by stature
# each class's wished speed as a share of the max speed (0: standing still)
CLASS_SPEED_FACTORS = np.array(
    [0.0] + [STANCE_FACTORS[decode(c).stature] for c in range(1, N_CLASSES)]
)
COAST_TOLERANCE = 0.5  # u/s per velocity component: a recorded velocity's rounding


def statures(walking: np.ndarray, crouching: np.ndarray) -> np.ndarray:
    """RUN, WALK or CROUCH per sample: crouch beats walk when both are set."""
    return np.where(crouching, CROUCH, np.where(walking, WALK, RUN))


def movement_classes(
    velocity: np.ndarray,
    max_speed: np.ndarray,
    walking: np.ndarray,
    crouching: np.ndarray,
    airborne: np.ndarray,
    jumping: np.ndarray,
    coasting: np.ndarray | bool = False,
) -> np.ndarray:
    """Classes for arrays of samples (any leading shape; velocity has a last axis of 3).
    coasting: slowing under friction alone (coasting()), so standing still at any speed."""
    vx, vy = velocity[..., 0], velocity[..., 1]
    speed = np.hypot(vx, vy)
    stature = statures(walking, crouching)
    factor = np.choose(stature, STANCE_FACTORS)
    threshold = np.where(airborne, AIRBORNE_MOVING, MOVING_FRACTION * max_speed * factor)
    moving = (speed >= threshold) & ~np.asarray(coasting)
    cls = encode(direction_bin(vx, vy), stature, jumping)
    return np.where(moving, cls, STAND_STILL)


def max_speeds(trace: Trace) -> np.ndarray:
    """(T, P) running speed of each player's held weapon."""
    return WEAPON_TABLE[trace.column("weapon"), W_SPEED]


def trace_classes(trace: Trace) -> np.ndarray:
    """(T, P) the movement class of every player at every tick, from the recorded motion."""
    return movement_classes(
        trace.velocities,
        max_speeds(trace),
        trace.column("walking") == 1,
        trace.column("duck") >= 0.5,
        trace.column("on_ground") == 0,
        jumps_ahead(trace.column("vz"), trace.tick_rate),
        coasting(trace),
    )


def coasting(trace: Trace) -> np.ndarray:
    """(T, P) bool: on the ground over the last trace tick, with a velocity that friction alone
    (simulator.physics.friction_speed, Source's) makes from the one before. A player
    that presses a key gains speed along it each tick, unless it is already faster than the
    stance allows there (slowing from a run to a walk): that counts as moving. False at the
    first tick and in traces whose tick does not span whole simulation ticks."""
    out = np.zeros((trace.n_ticks, trace.positions.shape[1]), dtype=bool)
    steps = TICK_RATE / trace.tick_rate
    if trace.n_ticks < 2 or steps != int(steps):
        return out
    v = trace.velocities[..., :2].astype(np.float64)
    expected = v[:-1]
    for _ in range(int(steps)):
        speed = np.hypot(expected[..., 0], expected[..., 1])[..., None]
        expected = expected * (friction_speed(speed) / np.maximum(speed, 1e-9))
    ground = trace.column("on_ground") == 1
    stature = statures(trace.column("walking") == 1, trace.column("duck") >= 0.5)
    stance = np.choose(stature, STANCE_FACTORS)
    slow_enough = np.hypot(*np.moveaxis(expected, -1, 0)) < (max_speeds(trace) * stance)[1:]
    exact = np.all(np.abs(v[1:] - expected) <= COAST_TOLERANCE, axis=-1)
    out[1:] = ground[1:] & ground[:-1] & slow_enough & exact
    return out


def jumps_ahead(vz: np.ndarray, tick_rate: int) -> np.ndarray:
    """(T, P) at tick resolution: any vertical velocity > 10 u/s in the next 0.25 s."""
    window = int(round(JUMP_WINDOW * tick_rate))
    up = (vz > JUMP_VZ).astype(np.int64)
    csum = np.vstack([np.zeros((1, up.shape[1]), np.int64), np.cumsum(up, axis=0)])
    t = np.arange(up.shape[0])
    end = np.minimum(t + window + 1, up.shape[0])
    return (csum[end] - csum[t]) > 0


def horizon_labels(classes: np.ndarray, valid: np.ndarray) -> np.ndarray:
    """(S, P) per-sample classes -> (S, P, 3) labels at t, +2 and +4 samples; MISSING where
    that sample is past the end or the player is not alive there."""
    n = classes.shape[0]
    out = np.full(classes.shape + (len(HORIZONS),), MISSING, dtype=np.int64)
    for h, ahead in enumerate(HORIZONS):
        if ahead < n:
            ok = valid[ahead:]
            out[: n - ahead, :, h] = np.where(ok, classes[ahead:], MISSING)
    return out
