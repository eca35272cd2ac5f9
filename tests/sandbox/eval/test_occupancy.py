"""Map occupancy and kill-location EMD: exact transport on the 120×120 radar grid."""

import numpy as np
import pytest

from sandbox.eval import METRICS, MetricOptions
from sandbox.eval.occupancy import GRID, emd, occupancy, radar_cells

from .builders import make_trace


def cell_width(world) -> float:
    return world.nav.radar_scale * world.nav.radar_size / GRID


def cell_centre(world, row: int, col: int) -> np.ndarray:
    (ox, oy), w = world.nav.radar_origin, cell_width(world)
    return np.array([ox + (col + 0.5) * w, oy - (row + 0.5) * w, 0.0])


def one_hot(row: int, col: int) -> np.ndarray:
    h = np.zeros(GRID * GRID)
    h[row * GRID + col] = 1.0
    return h


def test_radar_cells_grow_right_with_x_and_down_with_minus_y(dust2):
    (ox, oy), w = dust2.nav.radar_origin, cell_width(dust2)
    assert cell_width(dust2) == pytest.approx(37.5, abs=0.1)
    points = np.array([[ox + 1, oy - 1], [ox + w + 1, oy - 1], [ox + 1, oy - w - 1]])
    assert radar_cells(dust2, points).tolist() == [0, 1, GRID]


def test_identical_distributions_have_zero_emd():
    rng = np.random.default_rng(0)
    a = rng.random(GRID * GRID) * (rng.random(GRID * GRID) < 0.05)
    assert emd(a, a) == pytest.approx(0.0, abs=1e-9)
    assert emd(a, 7 * a) == pytest.approx(0.0, abs=1e-9)  # each side is normalised


@pytest.mark.parametrize(("drow", "dcol", "distance"), [(0, 4, 4.0), (3, 4, 5.0), (-7, 0, 7.0)])
def test_a_shifted_one_hot_moves_by_the_shift(drow, dcol, distance):
    assert emd(one_hot(50, 50), one_hot(50 + drow, 50 + dcol)) == pytest.approx(distance)


def test_a_spread_mass_shifted_moves_by_the_shift():
    a = one_hot(10, 10) + one_hot(40, 90) + 2 * one_hot(70, 20)
    b = one_hot(10, 16) + one_hot(40, 96) + 2 * one_hot(70, 26)
    assert emd(a, b) == pytest.approx(6.0)


def test_an_empty_side_has_no_emd():
    assert np.isnan(emd(one_hot(1, 1), np.zeros(GRID * GRID)))


def two_player_rounds(world, ct_cell, t_cell, ticks=50, rate=128):
    pos = np.zeros((ticks, 10, 3))
    pos[:, 0], pos[:, 5] = cell_centre(world, *ct_cell), cell_centre(world, *t_cell)
    alive = np.zeros((ticks, 10), np.int64)
    alive[:, [0, 5]] = 1
    return make_trace(pos, alive, rate=rate)


def test_occupancy_counts_alive_time_per_team(dust2):
    hist = occupancy([two_player_rounds(dust2, (30, 30), (60, 60), ticks=128)], dust2)
    assert hist[0, 30 * GRID + 30] == pytest.approx(1.0)  # 128 ticks at 128 Hz: one second
    assert hist[1, 60 * GRID + 60] == pytest.approx(1.0) and hist.sum() == pytest.approx(2.0)
    slow = occupancy([two_player_rounds(dust2, (30, 30), (60, 60), ticks=16, rate=16)], dust2)
    np.testing.assert_allclose(slow, hist)


def test_occupancy_emd_sums_the_teams(dust2):
    options = MetricOptions(dust2)
    reference = [two_player_rounds(dust2, (30, 30), (60, 60))]
    test = [two_player_rounds(dust2, (30, 32), (63, 56))]  # CT 2 cells, T 5 cells away
    result = METRICS["occupancy_emd"](test, reference, options)
    assert float(result.value) == pytest.approx(7.0) and bool(result.valid)
    assert float(METRICS["occupancy_emd"](reference, reference, options).value) == 0.0
    sides = METRICS["side_occupancy_emd"](test, reference, options)
    np.testing.assert_allclose(sides.value, [2.0, 5.0], atol=1e-9)  # the CT and T terms
    assert sides.valid.all()


def test_site_occupancy_emd_compares_each_site_within_its_rounds(dust2):
    def at(site, ct_cell, t_cell):
        trace = two_player_rounds(dust2, ct_cell, t_cell)
        trace.meta["scenario"]["bombsite"] = site
        return trace

    options = MetricOptions(dust2)
    reference = [at("A", (30, 30), (60, 60)), at("B", (80, 80), (90, 90))]
    test = [at("A", (30, 30), (60, 63)), at("B", (80, 84), (90, 90))]
    result = METRICS["site_occupancy_emd"](test, reference, options)
    np.testing.assert_allclose(result.value, [0.0, 3.0, 4.0, 0.0], atol=1e-9)
    assert result.valid.all()
    only_a = METRICS["site_occupancy_emd"](test[:1], reference, options)
    assert only_a.valid.tolist() == [True, True, False, False]  # no B rounds under test


def test_phase_occupancy_emd_splits_the_cts_at_the_last_ts_death(dust2):
    def dies_at_25(after_cell):
        pos = np.zeros((50, 10, 3))
        pos[:, 0], pos[:, 5] = cell_centre(dust2, 30, 30), cell_centre(dust2, 60, 60)
        pos[25:, 0] = cell_centre(dust2, *after_cell)  # where the CT goes once the T died
        alive = np.zeros((50, 10), np.int64)
        alive[:, 0], alive[:25, 5] = 1, 1
        return make_trace(pos, alive)

    options = MetricOptions(dust2)
    result = METRICS["phase_occupancy_emd"]([dies_at_25((30, 34))], [dies_at_25((30, 30))], options)
    np.testing.assert_allclose(result.value, [0.0, 4.0], atol=1e-9)  # only after it
    assert result.valid.all()
    survives = [two_player_rounds(dust2, (30, 30), (60, 60))]
    result = METRICS["phase_occupancy_emd"](survives, [dies_at_25((30, 30))], options)
    assert result.valid.tolist() == [True, False]  # no CT tick after a T death under test


def test_kill_location_emd_uses_the_killers_position(dust2):
    def round_with_kill(ct_cell):
        trace = two_player_rounds(dust2, ct_cell, (60, 60))
        trace.events = [
            {"kind": "elimination", "tick": 10, "source": "CT0", "target": "T0"},
            {"kind": "elimination", "tick": 20, "source": "T0", "target": "CT0"},
        ]
        return trace

    options = MetricOptions(dust2)
    result = METRICS["kill_location_emd"](
        [round_with_kill((30, 34))], [round_with_kill((30, 30))], options
    )
    assert float(result.value) == pytest.approx(4.0) and bool(result.valid)
    no_kills = two_player_rounds(dust2, (30, 30), (60, 60))
    assert not METRICS["kill_location_emd"]([no_kills], [round_with_kill((30, 30))], options).valid
