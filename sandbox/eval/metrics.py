"""The evaluation metrics of SPEC §7, registered by name. Distribution metrics compare the
traces under test with the reference traces; descriptive ones (mistakes, outcomes) describe
the traces under test only; minJADE/minJFDE roll options.policy out from the traces under test
(the nearest-neighbour baseline searches the reference)."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from scipy.stats import wasserstein_distance

from simulator.constants import SITE_NAMES
from simulator.trace import Trace

from . import combat, motion, occupancy, rounds, teamwork, trajectory
from .registry import MetricOptions, MetricResult, register


@register("occupancy_emd")
def occupancy_emd(
    traces: Sequence[Trace], reference: Sequence[Trace], options: MetricOptions
) -> MetricResult:
    """CT + T map-occupancy EMD in radar cells."""
    test, ref = (occupancy.occupancy(t, options.world) for t in (traces, reference))
    return MetricResult.of(occupancy.team_emd(test, ref))


@register("side_occupancy_emd")
def side_occupancy_emd(
    traces: Sequence[Trace], reference: Sequence[Trace], options: MetricOptions
) -> MetricResult:
    """Occupancy EMD per team, (CT, T), over all rounds: which side carries the pooled
    figure (their sum)."""
    test, ref = (occupancy.occupancy(t, options.world) for t in (traces, reference))
    return MetricResult.of(occupancy.team_emds(test, ref))


@register("site_occupancy_emd")
def site_occupancy_emd(
    traces: Sequence[Trace], reference: Sequence[Trace], options: MetricOptions
) -> MetricResult:
    """Occupancy EMD per bombsite and team, (A CT, A T, B CT, B T), each within the rounds
    played at that site: where the pooled EMD hides which site's rounds are off. Valid where
    both sides have rounds at the site."""
    values = []
    for site in SITE_NAMES:
        test, ref = (
            occupancy.occupancy([t for t in group if t.start.bombsite == site], options.world)
            for group in (traces, reference)
        )
        values += [occupancy.emd(test[team], ref[team]) for team in (0, 1)]
    return MetricResult.of(values)


@register("phase_occupancy_emd")
def phase_occupancy_emd(
    traces: Sequence[Trace], reference: Sequence[Trace], options: MetricOptions
) -> MetricResult:
    """The CTs' occupancy EMD (CT before, CT after) within the ticks while a T lives and
    those once every T is dead (the walk to the defuse, a third of CT time): which phase of
    the round the CT figure comes from. Valid where both sides have ticks in the phase."""
    values = []
    for phase in occupancy.PHASES:
        test, ref = (occupancy.occupancy(t, options.world, phase) for t in (traces, reference))
        values.append(occupancy.emd(test[0], ref[0]))
    return MetricResult.of(values)


@register("kill_location_emd")
def kill_location_emd(
    traces: Sequence[Trace], reference: Sequence[Trace], options: MetricOptions
) -> MetricResult:
    """CT + T EMD of the killers' positions, in radar cells."""
    test, ref = (occupancy.kill_locations(t, options.world) for t in (traces, reference))
    return MetricResult.of(occupancy.team_emd(test, ref))


def _wasserstein(test: list[np.ndarray], ref: list[np.ndarray]) -> MetricResult:
    a, b = np.concatenate([np.zeros(0), *test]), np.concatenate([np.zeros(0), *ref])
    if len(a) == 0 or len(b) == 0:
        return MetricResult.of(np.nan, False)
    return MetricResult.of(wasserstein_distance(a, b))


@register("lifetime_wasserstein")
def lifetime_wasserstein(
    traces: Sequence[Trace], reference: Sequence[Trace], options: MetricOptions
) -> MetricResult:
    """1-D Wasserstein distance of player lifetimes (s, capped)."""
    cap = options.lifetime_cap
    return _wasserstein(
        [combat.lifetimes(t, cap) for t in traces], [combat.lifetimes(t, cap) for t in reference]
    )


@register("shots_per_kill_wasserstein")
def shots_per_kill_wasserstein(
    traces: Sequence[Trace], reference: Sequence[Trace], options: MetricOptions
) -> MetricResult:
    """1-D Wasserstein distance of shots per kill of the players with a kill."""
    return _wasserstein(
        [combat.shots_per_kill(t) for t in traces], [combat.shots_per_kill(t) for t in reference]
    )


@register("speed_wasserstein")
def speed_wasserstein(
    traces: Sequence[Trace], reference: Sequence[Trace], options: MetricOptions
) -> MetricResult:
    """CT + T 1-D Wasserstein distance of living players' planar speeds (units/s)."""
    test, ref = (motion.pooled(motion.team_speeds, t) for t in (traces, reference))
    parts = [_wasserstein([a], [b]) for a, b in zip(test, ref, strict=True)]
    return MetricResult.of(sum(float(p.value) for p in parts), all(p.valid for p in parts))


@register("still_share")
def still_share(
    traces: Sequence[Trace], reference: Sequence[Trace], options: MetricOptions
) -> MetricResult:
    """Per team (CT, T): the share of living players' time spent standing."""
    return MetricResult.of(motion.still_shares(traces))


@register("stop_seconds")
def stop_seconds(
    traces: Sequence[Trace], reference: Sequence[Trace], options: MetricOptions
) -> MetricResult:
    """Per team (CT, T): the mean length of a stop, in seconds."""
    return MetricResult.of(motion.mean_stops(traces))


@register("stalled_seconds")
def stalled_seconds(
    traces: Sequence[Trace], reference: Sequence[Trace], options: MetricOptions
) -> MetricResult:
    """Per team (CT, T): seconds per round that living players press movement keys without
    getting anywhere (walking into a wall, jumping at a ledge)."""
    return MetricResult.of(motion.stalled_seconds(traces))


@register("stature_switches")
def stature_switches(
    traces: Sequence[Trace], reference: Sequence[Trace], options: MetricOptions
) -> MetricResult:
    """Per team (CT, T): changes of stature (run, walk, crouch) per 100 pairs of moving
    decisions: how often players switch between walking and running."""
    return MetricResult.of(motion.stature_switches(traces))


def _configuration_error(
    traces: Sequence[Trace],
    reference: Sequence[Trace],
    options: MetricOptions,
    configurations: Sequence[teamwork.Configuration],
) -> MetricResult:
    """Absolute % error of the rounds reaching each configuration; valid where the reference
    has such rounds."""
    test = teamwork.configuration_rounds(traces, options.world, configurations)
    ref = teamwork.configuration_rounds(reference, options.world, configurations)
    error = 100.0 * np.abs(test - ref) / np.maximum(ref, 1)
    return MetricResult(error, ref > 0)


@register("flank_error")
def flank_error(
    traces: Sequence[Trace], reference: Sequence[Trace], options: MetricOptions
) -> MetricResult:
    """Per flanking configuration F1-F5 (offense)."""
    return _configuration_error(traces, reference, options, teamwork.FLANKS)


@register("spread_error")
def spread_error(
    traces: Sequence[Trace], reference: Sequence[Trace], options: MetricOptions
) -> MetricResult:
    """Per spreading configuration S1-S6 (defense)."""
    return _configuration_error(traces, reference, options, teamwork.SPREADS)


@register("mistake_rounds")
def mistake_rounds(
    traces: Sequence[Trace], reference: Sequence[Trace], options: MetricOptions
) -> MetricResult:
    """Rounds with at least one A and one B positioning mistake; valid where some round is
    played at that site."""
    sites = {t.start.bombsite for t in traces}
    valid = [m.site in sites for m in teamwork.MISTAKES]
    return MetricResult(teamwork.mistake_rounds(traces, options.world), np.array(valid))


@register("ct_win")
def ct_win(
    traces: Sequence[Trace], reference: Sequence[Trace], options: MetricOptions
) -> MetricResult:
    """Per round 1 for a CT win, 0 for a T win (its mean is the CT win rate); rounds without
    a result are masked."""
    return MetricResult.of([combat.ct_won(t) for t in traces])


@register("round_length")
def round_length(
    traces: Sequence[Trace], reference: Sequence[Trace], options: MetricOptions
) -> MetricResult:
    """Per round, seconds from the start to the end."""
    return MetricResult.of([combat.round_length(t) for t in traces])


@register("kills_per_round")
def kills_per_round(
    traces: Sequence[Trace], reference: Sequence[Trace], options: MetricOptions
) -> MetricResult:
    """Per round, eliminations made by players."""
    return MetricResult.of([len(rounds.kills(t)) for t in traces])


@register("site_time_share")
def site_time_share(
    traces: Sequence[Trace], reference: Sequence[Trace], options: MetricOptions
) -> MetricResult:
    """Per team (CT, T): the share of its living time spent in A rounds (the pooled occupancy
    EMD's weight of the A rounds against the B rounds)."""
    return MetricResult.of(combat.first_site_time_share(traces))


@register("cleared_seconds")
def cleared_seconds(
    traces: Sequence[Trace], reference: Sequence[Trace], options: MetricOptions
) -> MetricResult:
    """Per bombsite (A, B): mean seconds from the last T's death to the round's end, over the
    rounds in which every T dies: how fast the CTs defuse a cleared site."""
    return MetricResult.of(combat.site_cleared_seconds(traces))


def _trajectory_errors(
    traces: Sequence[Trace], reference: Sequence[Trace], options: MetricOptions
) -> np.ndarray:
    policy = options.policy
    if policy is None:
        raise ValueError(
            "minJADE/minJFDE need options.policy: a Policy or one of "
            f"{sorted(trajectory.BASELINES)}"
        )
    if isinstance(policy, str):
        policy = trajectory.BASELINES[policy](reference, options.window_steps)
    return trajectory.trajectory_errors(
        traces,
        policy,
        k=options.k,
        stride=options.window_stride,
        seed=options.seed,
        steps=options.window_steps,
    )


@register("min_jade")
def min_jade(
    traces: Sequence[Trace], reference: Sequence[Trace], options: MetricOptions
) -> MetricResult:
    """Per 5 s window, in world units (trajectory.trajectory_errors gives both at once)."""
    return MetricResult.of(_trajectory_errors(traces, reference, options)[:, 0])


@register("min_jfde")
def min_jfde(
    traces: Sequence[Trace], reference: Sequence[Trace], options: MetricOptions
) -> MetricResult:
    """Per 5 s window, in world units."""
    return MetricResult.of(_trajectory_errors(traces, reference, options)[:, 1])
