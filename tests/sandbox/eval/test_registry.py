"""The registry: every metric of SPEC §7 on real simulated rounds, and the summaries."""

import numpy as np
import pytest

from sandbox.agents import AgentSystem
from sandbox.eval import (
    BASELINES,
    METRICS,
    MetricOptions,
    MetricResult,
    evaluate,
    median_iqr,
    over_runs,
    register,
)
from simulator.scenario import RetakesConfig
from simulator.sim import Simulator

EXPECTED = {
    "occupancy_emd": (),
    "side_occupancy_emd": (2,),
    "site_occupancy_emd": (4,),
    "phase_occupancy_emd": (2,),
    "kill_location_emd": (),
    "lifetime_wasserstein": (),
    "shots_per_kill_wasserstein": (),
    "speed_wasserstein": (),
    "still_share": (2,),
    "stop_seconds": (2,),
    "stalled_seconds": (2,),
    "stature_switches": (2,),
    "site_time_share": (2,),
    "cleared_seconds": (2,),
    "flank_error": (5,),
    "spread_error": (6,),
    "mistake_rounds": (2,),
    "ct_win": (2,),
    "round_length": (2,),
    "kills_per_round": (2,),
}


@pytest.fixture(scope="module")
def played(dust2):
    """Four short rulemove rounds at A: two under test, two as the reference."""
    traces = []
    for seed in range(4):
        sim = Simulator(dust2)
        obs = sim.reset(RetakesConfig(bombsite="A"), seed=seed)
        agents = AgentSystem(dust2, default_source="rulemove", seed=seed)
        agents.reset(obs)
        while sim.result is None:
            sim.step(agents.act(sim.observe()))
        traces.append(sim.trace())
    return traces[:2], traces[2:]


def test_the_registry_lists_every_metric():
    assert set(METRICS) == set(EXPECTED) | {"min_jade", "min_jfde"}


@pytest.mark.parametrize("policy", sorted(BASELINES))
def test_every_metric_returns_a_value_and_a_mask(dust2, played, policy):
    test, reference = played
    results = evaluate(test, reference, MetricOptions(dust2, policy=policy))
    assert set(results) == set(METRICS)
    for name, result in results.items():
        assert isinstance(result, MetricResult), name
        assert result.valid.dtype == bool and result.valid.shape == result.value.shape, name
        assert result.value.shape == EXPECTED.get(name, result.value.shape), name
    for name in ("occupancy_emd", "lifetime_wasserstein", "ct_win", "min_jade", "min_jfde"):
        assert results[name].valid.any(), name
    jade, jfde = results["min_jade"], results["min_jfde"]
    assert jade.value.shape == jfde.value.shape and len(jade.value) >= 2
    assert (jade.value[jade.valid] >= 0).all()


def test_baselines_rank_as_in_the_dissertation(dust2, played):
    """Ground truth < stand still < starting command, on windows every second of 4 rounds."""
    traces = [*played[0], *played[1]]

    def median(policy):
        options = MetricOptions(dust2, policy=policy, window_stride=8)
        return METRICS["min_jade"](traces, traces, options).summary().median

    assert median("ground_truth") < median("stand_still") < median("starting_command")


def test_results_mask_undefined_entries():
    result = MetricResult.of([1.0, np.nan, 3.0])
    assert result.valid.tolist() == [True, False, True]
    with pytest.raises(ValueError, match="shape"):
        MetricResult(np.zeros(3), np.ones(2, bool))


def test_median_and_iqr_over_runs():
    s = median_iqr(np.array([1.0, 2.0, 3.0, 4.0, 5.0]))
    assert (s.median, s.iqr, s.n) == (3.0, 2.0, 5) and str(s) == "3 ± 2"
    runs = [MetricResult.of(v) for v in (8.0, 8.4, 7.9, 9.0, np.nan)]
    assert over_runs(runs).median == pytest.approx(8.2) and over_runs(runs).n == 4
    assert np.isnan(median_iqr(np.zeros(0)).median)


def test_names_are_unique_and_checked(dust2):
    with pytest.raises(ValueError, match="already registered"):
        register("occupancy_emd")(lambda traces, reference, options: MetricResult.of(0.0))
    with pytest.raises(KeyError, match="unknown metric"):
        evaluate([], [], MetricOptions(dust2), names=["nope"])
