"""Flanking and spreading configurations and positioning mistakes on hand-made rounds."""

import numpy as np
import pytest

from sandbox.eval import METRICS, MetricOptions
from sandbox.eval.teamwork import FLANKS, SPREADS, configuration_rounds, mistake_rounds

from .builders import at_places

DEFENDER = {"T0": "BombsiteA"}


def flank_counts(world, rounds):
    counts = configuration_rounds(rounds, world, FLANKS).tolist()
    return dict(zip([c.name for c in FLANKS], counts, strict=True))


def test_a_flank_needs_its_places_exactly_two_offense_players_and_the_site(dust2):
    f1 = {"CT0": "ShortStairs", "CT1": "LongA", **DEFENDER}
    rounds = [
        at_places(dust2, [{"CT0": "CTSpawn", "CT1": "LongA", **DEFENDER}, f1, f1]),  # F3, F1
        at_places(dust2, [{**f1, "CT2": "LongA"}]),  # three offense players alive
        at_places(dust2, [f1], site="B"),  # wrong site
        at_places(dust2, [{"CT0": "ShortStairs", "CT1": "ShortStairs", **DEFENDER}]),  # multiset
    ]
    counts = flank_counts(dust2, rounds)
    assert counts == {"F1": 1, "F2": 0, "F3": 1, "F4": 0, "F5": 0}


def test_dead_players_leave_the_situation(dust2):
    """The third offense player dies at tick 1: from then on the two others flank."""
    f1 = {"CT0": "ShortStairs", "CT1": "LongA", **DEFENDER}
    trace = at_places(dust2, [{**f1, "CT2": "CTSpawn"}, f1])
    assert flank_counts(dust2, [trace])["F1"] == 1


def test_spreads_count_repeated_places(dust2):
    s2 = {"T0": "BombsiteA", "T1": "BombsiteA", "T2": "LongA", "CT0": "CTSpawn"}
    s5 = {"T0": "BombsiteB", "T1": "BombsiteB", "T2": "BDoors", "CT0": "Hole"}
    not_s2 = {"T0": "BombsiteA", "T1": "LongA", "T2": "LongA", "CT0": "CTSpawn"}
    rounds = [at_places(dust2, [s2]), at_places(dust2, [s5], "B"), at_places(dust2, [not_s2])]
    counts = configuration_rounds(rounds, dust2, SPREADS).tolist()
    assert counts == [0, 1, 0, 0, 1, 0]


def test_configuration_error_is_absolute_percent_against_the_reference(dust2):
    f1 = at_places(dust2, [{"CT0": "ShortStairs", "CT1": "LongA", **DEFENDER}])
    f3 = at_places(dust2, [{"CT0": "CTSpawn", "CT1": "LongA", **DEFENDER}])
    reference, test = [f1, f1, f1, f1, f3], [f1, f1, f1, f3, f3]
    result = METRICS["flank_error"](test, reference, MetricOptions(dust2))
    np.testing.assert_allclose(result.value[[0, 2]], [25.0, 100.0])
    assert result.valid.tolist() == [True, False, True, False, False]
    assert result.summary().median == pytest.approx(62.5)


def test_a_site_mistake_is_stepping_into_under_a_with_an_offense_player_there(dust2):
    setup = {"T0": "BombsiteA", "T1": "ExtendedA", "CT0": "CTSpawn"}
    step = {"T0": "UnderA", "T1": "ExtendedA", "CT0": "CTSpawn"}
    rounds = [
        at_places(dust2, [setup, step]),
        at_places(dust2, [{**setup, "CT0": "LongA"}, {**step, "CT0": "LongA"}]),  # no offense
        at_places(dust2, [{**setup, "T2": "LongA"}, {**step, "T2": "LongA"}]),  # not all held
        at_places(dust2, [step, setup]),  # the wrong order
    ]
    assert [mistake_rounds([r], dust2).tolist() for r in rounds] == [[1, 0], [0, 0], [0, 0], [0, 0]]


def test_b_site_mistake_and_the_metric_masks_unplayed_sites(dust2):
    setup = {"T0": "BombsiteB", "T1": "UpperTunnel", "CT0": "BDoors"}
    step = {"T0": "BDoors", "T1": "UpperTunnel", "CT0": "BDoors"}
    rounds = [at_places(dust2, [setup, step], "B"), at_places(dust2, [setup, setup], "B")]
    result = METRICS["mistake_rounds"](rounds, [], MetricOptions(dust2))
    assert result.value.tolist() == [0.0, 1.0] and result.valid.tolist() == [False, True]
