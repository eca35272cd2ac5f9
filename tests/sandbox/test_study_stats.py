"""The study's statistics on constructed rankings with known answers."""

import numpy as np
import pytest
from scipy import stats

from sandbox.study import stats as S
from sandbox.study.results import analyse
from sandbox.study.store import ATTENTION, Study


def draw(worth, n, rng):
    """n Plackett–Luce rankings of len(worth) items."""
    out = []
    for _ in range(n):
        items, ranking = list(range(len(worth))), []
        while items:
            w = np.array([worth[i] for i in items])
            ranking.append(items.pop(rng.choice(len(items), p=w / w.sum())))
        out.append(ranking)
    return np.array(out)


def test_plackett_luce_recovers_known_worths_and_is_flat_without_data():
    worth = np.array([0.5, 0.3, 0.15, 0.05])
    rankings = draw(worth, 4000, np.random.default_rng(0))
    assert S.plackett_luce(rankings, 4) == pytest.approx(worth, abs=0.02)
    assert S.plackett_luce(np.empty((0, 3), dtype=int), 3) == pytest.approx([1 / 3] * 3)
    always_last = np.array([[0, 1, 2], [1, 0, 2]] * 3)
    fitted = S.plackett_luce(always_last, 3)
    assert 0 < fitted[2] < 0.05 and fitted[0] == pytest.approx(fitted[1])  # finite, shrunk


def test_bootstrap_interval_covers_the_truth_and_narrows_with_data():
    worth = np.array([0.6, 0.3, 0.1])
    rng = np.random.default_rng(1)
    small, large = draw(worth, 40, rng), draw(worth, 400, rng)
    lo_s, hi_s = S.plackett_luce_intervals(small, np.arange(40) // 4, 3, reps=200)
    lo_l, hi_l = S.plackett_luce_intervals(large, np.arange(400) // 4, 3, reps=200)
    assert np.all(lo_l <= worth) and np.all(worth <= hi_l)
    assert np.all(hi_l - lo_l < hi_s - lo_s)


def test_ratings_do_not_depend_on_submission_order():
    # the case: "mlmove" first in 4 of 6 rankings; TrueSkill applied once in order
    # put another configuration first in one order and mlmove first in the reverse
    rankings = S.as_indices(
        [["gamebot", "rulemove", "mlmove"], ["gamebot", "mlmove", "rulemove"]]
        + [["mlmove", "rulemove", "gamebot"]] * 2
        + [["mlmove", "gamebot", "rulemove"]] * 2,
        ["mlmove", "rulemove", "gamebot"],
    )
    forward = S.trueskill_over_orders(rankings, 3)
    backward = S.trueskill_over_orders(rankings[::-1], 3)
    for a, b in zip(forward, backward, strict=True):
        assert a == pytest.approx(b)
    mu, spread, _ = forward
    assert mu.argmax() == 0 and np.all(spread > 0)  # mlmove first; the order's effect shown
    assert S.plackett_luce(rankings, 3).argmax() == 0
    assert S.plackett_luce(rankings, 3) == pytest.approx(S.plackett_luce(rankings[::-1], 3))


def test_friedman_matches_scipy_and_the_extremes():
    rng = np.random.default_rng(2)
    blocks = rng.random((12, 4)) + np.array([0.0, 0.2, 0.4, 0.6])
    ours, theirs = S.friedman(blocks), stats.friedmanchisquare(*blocks.T)
    assert ours["chi2"] == pytest.approx(theirs.statistic) and ours["p"] == pytest.approx(
        theirs.pvalue
    )
    same = np.tile([1.0, 2.0, 3.0], (8, 1))  # everyone agrees: W = 1
    assert S.friedman(same)["kendalls_w"] == pytest.approx(1.0) and S.friedman(same)["p"] < 0.001
    latin = np.array([[1, 2, 3], [2, 3, 1], [3, 1, 2]] * 2, dtype=float)  # balanced: W = 0
    assert S.friedman(latin)["chi2"] == pytest.approx(0.0) and S.friedman(latin)["p"] == 1.0
    assert all(d["p"] == 1.0 for d in S.conover(latin))  # equal rank sums


def test_conover_orders_pairs_and_adjusts_with_holm():
    same = np.tile([1.0, 2.0, 3.0], (8, 1))
    pairs = S.conover(same)
    assert [(d["a"], d["b"]) for d in pairs] == [(0, 1), (0, 2), (1, 2)]
    assert all(d["p"] == 0.0 and d["a_above_b"] == 1.0 for d in pairs)
    rng = np.random.default_rng(3)
    pairs = S.conover(rng.random((10, 4)))
    assert [d["p_holm"] for d in pairs] == pytest.approx(S.holm([d["p"] for d in pairs]))
    assert all(0.0 <= d["p"] <= 1.0 for d in pairs)


def test_holm_steps_down_and_caps_at_one():
    assert S.holm([0.01, 0.04, 0.03]) == pytest.approx([0.03, 0.06, 0.06])
    assert S.holm([0.5, 0.6]) == pytest.approx([1.0, 1.0])


def test_power_grows_with_participants_and_needed_reaches_it():
    powers = [S.friedman_power(b, 4, 0.3) for b in (3, 10, 30)]
    assert powers == sorted(powers) and powers[-1] > 0.95
    needed = S.participants_needed(4, 0.3)
    assert S.friedman_power(needed, 4, 0.3) >= 0.8 > S.friedman_power(needed - 1, 4, 0.3)
    assert S.participants_needed(4, 0.1) > needed > S.participants_needed(4, 0.5)


def _study(k_scenarios=2, attention=False):
    configs, scenarios, att = {}, {}, {}
    for s in range(k_scenarios):
        ids = []
        for c in ("good", "mid", "bad"):
            configs[f"{c}{s}"] = c
            ids.append(f"{c}{s}")
        if attention:
            configs[f"broken{s}"] = ATTENTION
            ids.append(f"broken{s}")
            att[f"s{s}"] = f"broken{s}"
        scenarios[f"s{s}"] = tuple(ids)
    return Study(scenarios, configs, {"agents": ["good", "mid", "bad"]}, attention=att)


def _response(participant, scenario, ranking):
    return {"participant": participant, "scenario": scenario, "ranking": ranking}


def test_analysis_drops_inattentive_participants_and_warns_when_few():
    study = _study(attention=True)
    responses = []
    for p in range(3):
        for s in range(2):
            order = [f"good{s}", f"mid{s}", f"bad{s}", f"broken{s}"]
            responses.append(_response(p, f"s{s}", order))
    inattentive = ["broken0", "bad0", "mid0", "good0"]  # the broken clip first
    responses.append(_response(9, "s0", inattentive))
    doc = analyse(study, responses)
    assert doc["participants"] == 3 and doc["excluded_inattentive"] == 1
    assert doc["configurations"]["good"]["mean_position"] == 1.0  # the broken clip is dropped
    assert doc["warning"] and "3 participant" in doc["warning"]
    assert doc["friedman"]["kendalls_w"] == pytest.approx(1.0)


def test_analysis_of_many_participants_has_no_warning_and_finds_the_order():
    study = _study()
    rng = np.random.default_rng(4)
    names = ["good", "mid", "bad"]
    responses = [
        _response(p, f"s{s}", [f"{names[i]}{s}" for i in ranking])
        for p in range(40)
        for s, ranking in enumerate(draw([0.6, 0.3, 0.1], 2, rng))
    ]
    doc = analyse(study, responses)
    assert doc["warning"] is None and doc["friedman"]["p"] < 0.001
    worth = {c: r["plackett_luce_worth"] for c, r in doc["configurations"].items()}
    assert worth["good"] > worth["mid"] > worth["bad"]
    pair = next(d for d in doc["conover"] if (d["a"], d["b"]) == ("good", "bad"))
    assert pair["p_holm"] < 0.001 and pair["a_above_b"] > 0.8
