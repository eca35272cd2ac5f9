"""KADE and DTWADE (SPEC §7) and push/save propagation."""

import numpy as np
import pytest

from model.data.similarity import dtwade, hold_after_death, kade, match_players, propagate_labels


def walk(start, velocity, steps, n=1):
    t = np.arange(steps)[:, None, None]
    return (
        np.asarray(start, float)[None, None, :]
        + t * np.asarray(velocity, float)
        + np.zeros((1, n, 1))
    )


def round_of(ct: list, t: list) -> dict:
    return {"CT": np.concatenate(ct, axis=1), "T": np.concatenate(t, axis=1)}


@pytest.fixture()
def rounds():
    a = round_of(
        [walk([0, 0, 0], [10, 0, 0], 40), walk([0, 500, 0], [0, 10, 0], 40)],
        [walk([1000, 0, 0], [0, 0, 0], 40)],
    )
    b = round_of(
        [walk([0, 0, 0], [12, 0, 0], 55), walk([0, 480, 0], [0, 9, 0], 55)],
        [walk([1000, 40, 0], [0, 0, 0], 55)],
    )
    c = round_of(
        [walk([-900, 0, 0], [0, -10, 0], 30), walk([-900, 500, 0], [0, -10, 0], 30)],
        [walk([0, 0, 0], [5, 5, 0], 30)],
    )
    return a, b, c


def test_zero_for_identical_rounds(rounds):
    a, _, _ = rounds
    assert kade(a, a) == 0.0 and dtwade(a, a) == 0.0


def test_invariant_to_player_order_and_symmetric(rounds):
    a, b, c = rounds
    swapped = {"CT": a["CT"][:, ::-1], "T": a["T"]}
    assert dtwade(swapped, b) == pytest.approx(dtwade(a, b))
    assert kade(swapped, b) == pytest.approx(kade(a, b))
    assert dtwade(a, b) == pytest.approx(dtwade(b, a))
    assert dtwade(a, b) < dtwade(a, c)  # similar rounds are nearer than different ones
    matching, _ = match_players(swapped, b)
    assert matching["CT"][1][matching["CT"][0] == 0][0] == 1  # swapped players re-paired


def test_time_warping_absorbs_speed_differences(rounds):
    a, _, _ = rounds
    slow = {team: np.repeat(traj, 2, axis=0) for team, traj in a.items()}  # same path, half speed
    assert dtwade(a, slow) == pytest.approx(0.0, abs=1e-9)
    assert kade(a, slow) < 10.0


def test_dead_players_stay_put():
    pos = walk([0, 0, 0], [1, 0, 0], 10, n=2)
    alive = np.ones((10, 2), dtype=bool)
    alive[5:, 1] = False
    held = hold_after_death(pos, alive)
    assert (held[5:, 1] == pos[4, 1]).all() and (held[:, 0] == pos[:, 0]).all()


def test_propagation_takes_the_nearest_labelled_round(rounds):
    a, b, c = rounds
    labels = propagate_labels({"b": b}, {"a": (a, 1), "c": (c, 0)})
    assert labels["b"][:2] == (1, "a")
    with pytest.raises(ValueError, match="hand-labelled"):
        propagate_labels({"b": b}, {})
