"""minJADE / minJFDE rollouts in the simplified world and their baselines."""

import math

import numpy as np
import pytest

from model.movement import N_CLASSES, RUN, WALK, encode
from sandbox.eval import METRICS, MetricOptions
from sandbox.eval.trajectory import (
    STEP_SECONDS,
    LoggedRound,
    NearestNeighbour,
    ground_truth,
    rollout,
    sample,
    stand_still,
    starting_command,
    trajectory_errors,
    window_errors,
)
from simulator.constants import WALK_FACTOR
from simulator.weapons import WEAPONS

from .builders import make_trace

RATE, SPEED = 128, WEAPONS["ak47"].max_speed
STEP_MEAN = np.arange(1, 41).mean()  # mean steps from the start over a window


def class_velocity(direction: int, stature: int) -> np.ndarray:
    speed = SPEED * (WALK_FACTOR if stature == WALK else 1.0)
    angle = math.radians(22.5 * direction)
    return speed * np.array([math.cos(angle), math.sin(angle), 0.0])


def moving_round(seconds=6.0, turn_at=None, die_at=None, offset=0.0):
    """CT0 runs at 45° (turning to 90° at `turn_at` s, dying at `die_at` s), T0 walks at
    202.5°, CT1 stands: every player at a constant class velocity, integrated per tick."""
    ticks = int(seconds * RATE) + 1
    vel = np.zeros((ticks, 10, 3))
    vel[:, 0] = class_velocity(2, RUN)
    if turn_at is not None:
        vel[int(turn_at * RATE) :, 0] = class_velocity(4, RUN)
    vel[:, 5] = class_velocity(9, WALK)
    start = np.zeros((10, 3))
    start[[0, 1, 5]] = [[offset, 0, 0], [300, 0, 0], [0, 500, 0]]
    pos = start + np.concatenate([np.zeros((1, 10, 3)), np.cumsum(vel[:-1], axis=0) / RATE])
    alive = np.zeros((ticks, 10), np.int64)
    alive[:, [0, 1, 5]] = 1
    if die_at is not None:
        alive[int(die_at * RATE) :, 0] = 0
    walking = np.zeros((ticks, 10), np.int64)
    walking[:, 5] = 1
    return make_trace(pos, alive, velocity=vel, walking=walking)


def errors(policy, trace, **kw):
    return trajectory_errors([trace], policy, **kw)


def test_ground_truth_commands_reproduce_constant_class_motion():
    logged = LoggedRound.from_trace(moving_round())
    assert logged.step_ticks == 16
    assert logged.commands[0, [0, 1, 5]].tolist() == [encode(2, RUN), 0, encode(9, WALK)]
    np.testing.assert_allclose(errors(ground_truth, moving_round()), 0.0, atol=1e-9)
    np.testing.assert_allclose(errors(ground_truth, moving_round(turn_at=2.0)), 0.0, atol=1e-9)


def test_stand_still_error_is_the_distance_travelled():
    speeds = np.array([SPEED, SPEED * WALK_FACTOR, 0.0])
    jade, jfde = errors(stand_still, moving_round())[0]
    assert jade == pytest.approx(speeds.mean() * STEP_SECONDS * STEP_MEAN)
    assert jfde == pytest.approx(speeds.mean() * STEP_SECONDS * 40)


def test_a_player_dying_in_the_window_counts_until_its_last_alive_step():
    """CT0 dies at 3 s (step 24): its error covers steps 1..23, its final error step 23."""
    jade, jfde = errors(stand_still, moving_round(die_at=3.0))[0]
    walk = SPEED * WALK_FACTOR * STEP_SECONDS
    run = SPEED * STEP_SECONDS
    assert jade == pytest.approx((run * 12 + walk * STEP_MEAN) / 3)
    assert jfde == pytest.approx((run * 23 + walk * 40) / 3)


def test_starting_command_holds_the_first_command():
    assert errors(starting_command, moving_round())[0, 0] == pytest.approx(0.0, abs=1e-9)
    jade, jfde = errors(starting_command, moving_round(turn_at=2.0))[0]
    # after 2 s (step 16) CT0 goes 45° off: the gap grows by 2 sin(22.5°) × a run step
    gap = 2 * math.sin(math.radians(22.5)) * SPEED * STEP_SECONDS * np.arange(1, 25)
    assert jade == pytest.approx(gap.sum() / 40 / 3)
    assert jfde == pytest.approx(gap[-1] / 3)


def test_nearest_neighbour_replays_the_nearest_reference_windows_commands():
    query = moving_round(turn_at=2.0)
    reference = [moving_round(offset=800.0), moving_round(turn_at=2.0, offset=20.0)]
    policy = NearestNeighbour(reference, stride=8)
    logged = LoggedRound.from_trace(query)
    nearest = policy.neighbours(logged, 0, k=6)
    assert len(nearest) == 6 and nearest[0] == 2  # reference 1's first window (2 per round)
    assert errors(policy, query)[0, 0] == pytest.approx(0.0, abs=1e-9)  # min over the 6


def test_sampling_follows_the_distribution_and_the_seed():
    probs = np.zeros((20000, N_CLASSES))
    probs[:, [3, 7]] = [1.0, 3.0]  # unnormalised
    drawn = sample(probs, np.random.default_rng(0))
    assert set(drawn.tolist()) == {3, 7} and (drawn == 7).mean() == pytest.approx(0.75, abs=0.02)

    def uniform(state):
        return np.full((10, N_CLASSES), 1.0 / N_CLASSES)

    once, again = (errors(uniform, moving_round(), seed=4) for _ in range(2))
    np.testing.assert_array_equal(once, again)
    assert not np.array_equal(once, errors(uniform, moving_round(), seed=5))


def test_the_joint_errors_are_the_minimum_over_the_rollouts():
    logged = LoggedRound.from_trace(moving_round())

    def uniform(state):
        return np.full((10, N_CLASSES), 1.0 / N_CLASSES)

    paths = rollout(logged, 0, uniform, 6, np.random.default_rng(1))
    assert paths.shape == (6, 41, 10, 3)
    each = np.array([window_errors(logged, 0, paths[i : i + 1]) for i in range(6)])
    assert len(np.unique(each[:, 0])) == 6  # the rollouts differ
    np.testing.assert_allclose(window_errors(logged, 0, paths), each.min(axis=0))
    np.testing.assert_array_equal(paths[:, :, 2:5], 0.0)  # absent players stay put


def test_rates_without_a_125_ms_tick_are_refused():
    trace = moving_round()
    trace.meta["tick_rate"] = 100
    with pytest.raises(ValueError, match="125"):
        LoggedRound.from_trace(trace)


def test_the_metrics_take_a_baseline_name_or_a_policy(dust2):
    traces = [moving_round(seconds=12.0)]
    by_name = METRICS["min_jade"](traces, traces, MetricOptions(dust2, policy="stand_still"))
    by_fn = METRICS["min_jade"](traces, traces, MetricOptions(dust2, policy=stand_still))
    assert by_name.value.shape == (2,) and by_name.valid.all()
    np.testing.assert_array_equal(by_name.value, by_fn.value)
    with pytest.raises(ValueError, match="policy"):
        METRICS["min_jfde"](traces, traces, MetricOptions(dust2))
