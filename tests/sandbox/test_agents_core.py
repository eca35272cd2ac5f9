"""Behaviour-tree nodes, movement classes → keys, the aim controller and the fire table."""

import math

import numpy as np
import pytest

from model.movement import (
    CROUCH,
    N_CLASSES,
    STAND_STILL,
    WALK,
    decode,
    direction_bin,
    encode,
    keys_for,
)
from sandbox.agents import aim as A
from sandbox.agents.bt import Action, Blackboard, Condition, Parallel, Selector, Sequence, Status
from simulator.constants import DT
from simulator.physics import wish_velocity

S, F, R = Status.SUCCESS, Status.FAILURE, Status.RUNNING


def script(*results):
    """An action returning the given statuses in turn, counting its ticks."""
    calls = []

    def fn(ctx):
        calls.append(1)
        return results[min(len(calls) - 1, len(results) - 1)]

    return Action("scripted", fn), calls


def test_sequence_stops_at_failure_and_resumes_running_child():
    first, first_calls = script(S)
    second, second_calls = script(R, S)
    seq = Sequence("seq", first, second)
    assert seq.tick(None) is R
    assert seq.tick(None) is S  # resumed at the running child: first not ticked again
    assert len(first_calls) == 1 and len(second_calls) == 2
    fail, _ = script(F)
    after, after_calls = script(S)
    assert Sequence("s", fail, after).tick(None) is F and not after_calls


def test_selector_takes_the_first_success_and_fails_when_all_fail():
    fail, _ = script(F)
    ok, _ = script(S)
    never, never_calls = script(S)
    assert Selector("sel", fail, ok, never).tick(None) is S and not never_calls
    assert Selector("sel", script(F)[0], script(F)[0]).tick(None) is F


def test_parallel_needs_counts():
    par = Parallel("par", script(S)[0], script(R)[0], need=1)
    assert par.tick(None) is S
    assert Parallel("par", script(S)[0], script(R)[0]).tick(None) is R
    assert Parallel("par", script(F)[0], script(R)[0]).tick(None) is F


def test_reset_forgets_the_running_child_and_walk_lists_nodes():
    first, first_calls = script(S)
    second, _ = script(R)
    seq = Sequence("seq", first, Selector("inner", second))
    seq.tick(None)
    seq.reset()
    seq.tick(None)
    assert len(first_calls) == 2
    assert [n.name for n in seq.walk()] == ["seq", "scripted", "inner", "scripted"]
    with pytest.raises(ValueError, match="needs at least one child"):
        Sequence("empty")


def test_condition_and_blackboard_inspection():
    bb = Blackboard(memory={"T0": [1, 2]})
    assert Condition("has memory", lambda ctx: bool(ctx["memory"])).tick(bb) is S
    snapshot = bb.inspect()
    snapshot["memory"]["T0"].append(3)
    assert bb["memory"]["T0"] == [1, 2]  # inspection is a copy
    bb.reset()
    assert bb == {}


def test_movement_class_encoding_round_trips():
    assert decode(STAND_STILL).moving is False
    seen = set()
    for c in range(1, N_CLASSES):
        m = decode(c)
        assert encode(m.direction, m.stature, m.jump) == c
        seen.add((m.direction, m.stature, m.jump))
    assert len(seen) == 96
    assert direction_bin(1, 0) == 0 and direction_bin(0, 1) == 4 and direction_bin(-1, -0.01) == 8
    assert direction_bin(math.cos(math.radians(11.0)), math.sin(math.radians(11.0))) == 0
    assert direction_bin(math.cos(math.radians(12.0)), math.sin(math.radians(12.0))) == 1
    with pytest.raises(ValueError, match="out of range"):
        decode(N_CLASSES)


def test_encoding_works_on_arrays_as_labelling_uses_it():
    directions, statures = np.arange(16), np.arange(16) % 3
    classes = encode(directions, statures, directions % 2 == 1)
    assert classes.tolist() == [
        encode(int(d), int(s), bool(d % 2)) for d, s in zip(directions, statures, strict=True)
    ]
    angles = np.radians(22.5 * directions)
    assert direction_bin(np.cos(angles), np.sin(angles)).tolist() == directions.tolist()


@pytest.mark.parametrize("yaw", [0.0, 37.0, 90.0, 181.5, -123.0, 359.0])
def test_keys_move_exactly_in_every_class_direction(yaw):
    for c in range(N_CLASSES):
        forward, side, walk, crouch, jump = keys_for(c, yaw)
        m = decode(c)
        if not m.moving:
            assert (forward, side, walk, crouch, jump) == (0.0, 0.0, False, False, False)
            continue
        wx, wy, speed = wish_velocity(yaw, forward, side, 225.0)
        assert wx == pytest.approx(math.cos(m.angle), abs=1e-9)
        assert wy == pytest.approx(math.sin(m.angle), abs=1e-9)
        assert speed == pytest.approx(225.0)
        assert (walk, crouch, jump) == (m.stature == WALK, m.stature == CROUCH, m.jump)


def settle(controller, start, target, ticks=256):
    yaw, pitch = start
    trace = []
    for _ in range(ticks):
        dy, dp = controller.step(yaw, pitch, *target)
        trace.append((dy, dp))
        yaw, pitch = yaw + dy, pitch + dp
    return yaw, pitch, np.array(trace)


def test_aim_controller_settles_within_the_speed_and_acceleration_limits():
    ctl = A.AimController(DT)
    ctl.reset(0.0, 0.0)
    yaw, pitch, steps = settle(ctl, (0.0, 0.0), (120.0, 20.0))
    assert yaw == pytest.approx(120.0, abs=0.05) and pitch == pytest.approx(20.0, abs=0.05)
    assert np.abs(steps).max() <= A.MAX_SPEED + 1e-9
    assert np.abs(np.diff(steps, axis=0)).max() <= A.MAX_ACCEL + 1e-9
    path = np.cumsum(steps[:, 0])
    assert path.max() <= 120.0 * 1.1  # damped: overshoot stays small


def test_aim_controller_turns_the_short_way_round():
    ctl = A.AimController(DT)
    ctl.reset(170.0, 0.0)
    _, _, steps = settle(ctl, (170.0, 0.0), (-170.0, 0.0))
    assert steps[:, 0].sum() == pytest.approx(20.0, abs=0.1)  # +20° through 180, not -340°


def test_fire_table_spray_burst_tap():
    trigger = A.Trigger()
    assert all(trigger.pull(500.0, t * DT, True) for t in range(50))  # spray
    burst = A.Trigger()
    pulls = []
    for t in range(int(1.5 / DT)):
        fired = bool(pulls) and pulls[-1] and t % 13 == 0
        pulls.append(burst.pull(900.0, t * DT, fired))
    assert 0 < sum(pulls) < len(pulls)  # bursts with pauses between them
    tap = A.Trigger()
    assert tap.pull(1500.0, 0.0, False)
    assert not tap.pull(1500.0, DT, True)  # one shot, then a pause
    assert not tap.pull(1500.0, 0.2, False)
    assert tap.pull(1500.0, 0.5, False)


def test_crosshair_ray_hits_the_box():
    eye = (0.0, 0.0, 64.0)
    assert A.crosshair_on(eye, 0.0, 0.0, (300.0, 0.0, 0.0), 72.0)
    assert not A.crosshair_on(eye, 10.0, 0.0, (300.0, 0.0, 0.0), 72.0)  # 53 units to the side
    assert not A.crosshair_on(eye, 0.0, -20.0, (300.0, 0.0, 0.0), 72.0)  # over the head


def test_thinking_every_other_tick_turns_at_the_same_rate():
    every, other = A.AimController(DT), A.AimController(DT, ticks=2)
    every.reset(0.0, 0.0)
    other.reset(0.0, 0.0)
    yaw_every = yaw_other = 0.0
    for tick in range(128):
        yaw_every += every.step(yaw_every, 0.0, 90.0, 0.0)[0]
        if tick % 2 == 0:
            per_tick = other.step(yaw_other, 0.0, 90.0, 0.0)[0]
        yaw_other += per_tick  # the simulator repeats the command on the odd tick
        assert abs(per_tick) <= A.MAX_SPEED + 1e-9
    assert yaw_every == pytest.approx(90.0, abs=0.5) and yaw_other == pytest.approx(90.0, abs=0.5)
