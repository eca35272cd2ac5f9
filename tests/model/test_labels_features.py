"""Movement labels from velocities (SPEC §4) and token features (SPEC §5)."""

import math

import numpy as np
import pytest

from model import features as F
from model.data.labels import (
    MISSING,
    coasting,
    horizon_labels,
    jumps_ahead,
    movement_classes,
    trace_classes,
)
from model.movement import STAND_STILL, decode, encode
from simulator.sim import Simulator
from tests.simulator.helpers import make_scenario, open_ground


def classify(vx, vy, walking=False, crouching=False, airborne=False, jumping=False, vmax=225.0):
    flags = (np.array([v]) for v in (vmax, walking, crouching, airborne, jumping))
    return int(movement_classes(np.array([[vx, vy, 0.0]]), *flags)[0])


@pytest.mark.parametrize("direction", range(16))
def test_each_direction_bin(direction):
    for offset in (-11.0, 0.0, 11.0):  # within ±11.25° of the bin centre
        a = math.radians(22.5 * direction + offset)
        assert decode(classify(200 * math.cos(a), 200 * math.sin(a))).direction == direction


def test_moving_thresholds_per_stature():
    # moving from 10% of that stature's max speed
    assert classify(22.4, 0) == 0 and classify(22.6, 0) == encode(0, 0)
    walk = 0.1 * 225 * 0.52
    assert classify(walk - 0.1, 0, walking=True) == 0
    assert classify(walk + 0.1, 0, walking=True) == encode(0, 1)
    crouch = 0.1 * 225 * 0.34
    assert classify(crouch + 0.1, 0, crouching=True) == encode(0, 2)
    assert classify(crouch + 0.1, 0, crouching=True, walking=True) == encode(0, 2)  # crouch wins
    assert classify(0, 3.1, airborne=True) == encode(4, 0)  # 3 u/s is enough in the air
    assert classify(0, 2.9, airborne=True) == 0
    assert classify(0, 100, jumping=True) == encode(4, 0, jump=True)


def test_jumps_look_ahead_a_quarter_second():
    vz = np.zeros((200, 1))
    vz[100] = 50.0
    ahead = jumps_ahead(vz, 128)[:, 0]
    assert ahead[100] and ahead[100 - 32] and not ahead[100 - 33] and not ahead[101]


def test_horizon_labels_mask_missing():
    classes = np.arange(6)[:, None].repeat(2, axis=1)
    valid = np.ones((6, 2), dtype=bool)
    valid[4, 1] = False  # player 1 dead at sample 4
    labels = horizon_labels(classes, valid)
    assert labels[0, 0].tolist() == [0, 2, 4]
    assert labels[0, 1].tolist() == [0, 2, MISSING]
    assert labels[3, 0].tolist() == [3, 5, MISSING]  # past the end


def test_position_encoding():
    corner = F.encode_positions(F.BOUNDS_LO[None])[0]
    assert corner[:3].tolist() == [-1, -1, -1]
    centre = F.encode_positions(((F.BOUNDS_LO + F.BOUNDS_HI) / 2)[None])[0]
    assert np.allclose(centre[:3], 0) and np.allclose(centre[3:6], 0)  # sin(0)
    assert np.allclose(centre[6:9], 1)  # cos(0)
    assert corner.shape == (63,)


def test_crosshair_angle_and_clamped_timers():
    pos = np.array([[[0, 0, 0], [500, 0, 0], [0, 500, 0]]], dtype=float)  # CT, T, T
    is_t = np.array([[False, True, True]])
    alive = np.ones((1, 3), dtype=bool)
    eye = np.full((1, 3), 64.0)
    angle = F.crosshair_angles(pos, eye, np.array([[45.0, 0, 0]]), np.zeros((1, 3)), alive, is_t)
    assert angle[0, 0] == pytest.approx(45.0)  # both Ts 500 away; the first is 45° off
    assert angle[0, 1] == pytest.approx(180.0)  # T1 looks away from the CT
    times = np.array([0.0, 1.0, 2.0, 9.0])
    flags = np.array([[False], [True], [False], [False]])
    assert F.seconds_since(flags, times)[:, 0].tolist() == [np.inf, 0.0, 1.0, 8.0]
    raw = F.raw_tokens(
        pos,
        alive,
        is_t,
        np.array([1]),
        np.array([10.0]),
        np.array([[45.0, 180.0, np.inf]]),
        np.full((1, 3, 5), np.inf),
        np.array([1]),
        np.array([[1000.0, -500.0, 20.0]]),
    )
    named = dict(zip(F.RAW_NAMES, raw[0, 0], strict=True))
    assert named["crosshair_angle"] == 1.0 and named["since_shot"] == 1.0  # clamped
    assert named["site_b"] == 1.0 and named["bomb_time_left"] == pytest.approx(0.75)
    tokens = F.expand(raw)
    assert tokens.shape == (1, 3, F.N_FEATURES) == (1, 3, 81)
    counts = [(t[-2] * 5, t[-1] * 5) for t in tokens[0]]  # living teammates, enemies
    assert counts == [(1, 2), (2, 1), (2, 1)]
    raw[0, 2, F.RAW_NAMES.index("alive")] = 0.0  # T1 dies
    assert F.expand(raw)[0, 0, -1] * 5 == pytest.approx(1) and F.expand(raw)[0, 1, -2] * 5 == 1
    bomb = dict(zip(F.FEATURE_NAMES, tokens[0, 1], strict=True))  # T0 at (500, 0, 0)
    assert (bomb["bomb_direction_x"], bomb["bomb_direction_y"]) == pytest.approx(
        (0.5**0.5, -(0.5**0.5)), abs=1e-6
    )
    far = math.log1p(F.BOMB_FAR / F.BOMB_NEAR)
    assert bomb["bomb_distance"] == pytest.approx(
        math.log1p(math.dist((500, -500, 20), (0, 0, 0)) / F.BOMB_NEAR) / far, abs=1e-6
    )


def test_released_keys_label_stand_still_at_speed(dust2):
    """Friction alone slowing a player means its keys are up: "stand still" from the first
    tick, not ~0.35 s later when the speed drops under 10%; slowing from a run to a walk with
    the keys held stays moving."""
    sim = Simulator(dust2)
    sim.reset(make_scenario([{"team": "CT", "position": tuple(open_ground(dust2)), "yaw": 90.0}]))
    sim.step({"CT0": {"forward": 1.0}})
    sim.run(127)  # full speed
    sim.step({"CT0": {}})
    sim.run(63)  # coasting for 0.5 s
    sim.step({"CT0": {"forward": 1.0}})
    sim.run(63)
    sim.step({"CT0": {"forward": 1.0, "walk": True}})
    sim.run(31)
    trace = sim.trace()
    speed = np.hypot(trace.velocities[:, 0, 0], trace.velocities[:, 0, 1])
    classes = trace_classes(trace)[:, 0]
    # trace tick k + 1 holds the state after the command of step k
    assert speed[129] > 200 and speed[160] > 25  # still fast after the release
    assert (classes[129:193] == STAND_STILL).all()
    assert (classes[100:129] == encode(4, 0)).all() and (classes[196:257] == encode(4, 0)).all()
    assert (classes[257:289] == encode(4, 1)).all()  # slowing to a walk: keys held
    assert coasting(trace)[129:193, 0].all() and not coasting(trace)[257:289, 0].any()
