"""The statistics of a ranking study, each independent of the order responses came in.

Rankings are integer arrays (n rankings × k configurations, best first) of configuration
indices; `blocks` are participants (their rankings carry one participant's judgement, so the
tests treat a participant, not a ranking, as the independent unit).

- TrueSkill over many shuffled orders: its updates depend on the order, so the mean over
  orders is the rating and the spread over orders is reported beside it.
- Plackett–Luce worths by Hunter's MM algorithm (with a weak Gamma prior so a configuration
  always ranked last keeps a finite worth), confidence intervals by resampling participants.
- Friedman's test on each participant's mean positions, Kendall's W as its effect size,
  Conover's pairwise post-hoc test with Holm's adjustment, and the share of participants who
  put one configuration above another as the pairwise effect size.
- The approximate power of the Friedman test (noncentral χ², λ = (b − 1)(k − 1)W).
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence

import numpy as np
import trueskill
from scipy import stats

ORDERS = 40  # shuffled submission orders TrueSkill is averaged over (its updates are slow)
BOOTSTRAP = 1000  # participant resamples for the Plackett–Luce intervals
PRIOR = 0.1  # Gamma(1 + PRIOR, PRIOR) prior on each worth (mean-one scale)
ALPHA = 0.05
POWER_TARGET = 0.8
EFFECTS = {"small": 0.1, "moderate": 0.3, "large": 0.5}  # Kendall's W (Cohen-style labels)


def trueskill_over_orders(rankings: np.ndarray, k: int, orders: int = ORDERS, seed: int = 0):
    """Per configuration: TrueSkill mu averaged over `orders` shuffled orders of the rankings,
    the sd of mu across orders (how much the order alone moves it) and the mean sigma. The
    rankings are sorted first, so any submission order gives the same numbers."""
    canonical = sorted(tuple(int(c) for c in r) for r in rankings)
    rng = np.random.default_rng(seed)
    env = trueskill.TrueSkill(draw_probability=0.0)
    mu = np.empty((orders, k))
    sigma = np.empty((orders, k))
    for o in range(orders):
        ratings = [env.create_rating() for _ in range(k)]
        for i in rng.permutation(len(canonical)):
            ranking = canonical[i]
            teams = [(ratings[c],) for c in ranking]
            for c, (new,) in zip(ranking, env.rate(teams, ranks=range(len(ranking))), strict=True):
                ratings[c] = new
        mu[o] = [r.mu for r in ratings]
        sigma[o] = [r.sigma for r in ratings]
    return mu.mean(axis=0), mu.std(axis=0), sigma.mean(axis=0)


def plackett_luce(
    rankings: np.ndarray, k: int, iterations: int = 1000, start: np.ndarray | None = None
) -> np.ndarray:
    """Plackett–Luce worths (sum 1) of k configurations from full rankings, by Hunter's (2004)
    minorise–maximise updates with a Gamma prior (a MAP estimate: finite for every
    configuration, and equal worths when there is no data). `start`: worths to begin from."""
    rankings = np.asarray(rankings, dtype=np.int64)
    n = len(rankings)
    wins = np.bincount(rankings[:, :-1].ravel(), minlength=k).astype(np.float64)
    worth = np.ones(k) if start is None else start * (k / start.sum())
    for _ in range(iterations):
        w = worth[rankings]  # (n, k) worth of the item at each position
        remaining = np.cumsum(w[:, ::-1], axis=1)[:, ::-1][:, :-1]  # choice sets, stage s
        reach = np.cumsum(1.0 / remaining, axis=1)  # stages each position takes part in
        per_position = np.concatenate([reach, reach[:, -1:]], axis=1)
        denominator = np.bincount(rankings.ravel(), per_position.ravel(), minlength=k)
        new = (wins + PRIOR) / (denominator + PRIOR) if n else worth
        new *= k / new.sum()
        if np.allclose(new, worth, rtol=1e-8, atol=0):
            worth = new
            break
        worth = new
    return worth / worth.sum()


def plackett_luce_intervals(
    rankings: np.ndarray, participants: np.ndarray, k: int, seed: int = 0, reps: int = BOOTSTRAP
) -> tuple[np.ndarray, np.ndarray]:
    """95% percentile intervals of the worths from resampling participants with replacement
    (all of a participant's rankings together): (k,) low and (k,) high."""
    rng = np.random.default_rng(seed)
    people = np.unique(participants)
    rows = {p: np.flatnonzero(participants == p) for p in people}
    draws = np.empty((reps, k))
    centre = plackett_luce(rankings, k)  # each resample starts from it: fewer iterations
    for b in range(reps):
        picked = rng.choice(people, size=len(people), replace=True)
        draws[b] = plackett_luce(
            rankings[np.concatenate([rows[p] for p in picked])], k, start=centre
        )
    return np.percentile(draws, 2.5, axis=0), np.percentile(draws, 97.5, axis=0)


def block_positions(rankings: np.ndarray, participants: np.ndarray, k: int) -> np.ndarray:
    """(b, k): each participant's mean position (1 = first) of each configuration."""
    people = np.unique(participants)
    positions = np.empty(rankings.shape, dtype=np.float64)
    positions[np.arange(len(rankings))[:, None], rankings] = np.arange(1, k + 1)
    return np.stack([positions[participants == p].mean(axis=0) for p in people])


def friedman(blocks: np.ndarray) -> dict:
    """Friedman's test (tie-corrected) over blocks × k scores, lower = better: chi², p, and
    Kendall's W = chi² / (b (k − 1))."""
    b, k = blocks.shape
    ranks = stats.rankdata(blocks, axis=1)
    sums = ranks.sum(axis=0)
    ties = sum(np.sum(c**3 - c) for c in (np.unique(row, return_counts=True)[1] for row in ranks))
    correction = 1.0 - ties / (b * k * (k * k - 1))
    chi2 = (12.0 / (b * k * (k + 1)) * np.sum(sums**2) - 3.0 * b * (k + 1)) / correction
    if not np.isfinite(chi2):  # every block ties everything
        chi2 = 0.0
    return {
        "chi2": float(chi2),
        "df": k - 1,
        "p": float(stats.chi2.sf(chi2, k - 1)),
        "kendalls_w": float(chi2 / (b * (k - 1))),
    }


def conover(blocks: np.ndarray) -> list[dict]:
    """Conover's post-hoc test after Friedman for every pair (a, b): t on the difference of
    rank sums with (b − 1)(k − 1) degrees of freedom, two-sided p and Holm's adjusted p; the
    effect size is the share of blocks that score a better than b (ties count half)."""
    b, k = blocks.shape
    ranks = stats.rankdata(blocks, axis=1)
    sums = ranks.sum(axis=0)
    spread = 2.0 * (b * np.sum(ranks**2) - np.sum(sums**2)) / ((b - 1) * (k - 1))
    pairs = list(itertools.combinations(range(k), 2))
    i, j = np.array(pairs).T
    diff = sums[i] - sums[j]
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.where(spread > 0, diff / np.sqrt(max(spread, 0.0)), np.sign(diff) * np.inf)
    p = np.where(np.isfinite(t), 2.0 * stats.t.sf(np.abs(t), (b - 1) * (k - 1)), 0.0)
    p = np.where(diff == 0, 1.0, p)
    better = ((blocks[:, i] < blocks[:, j]) + 0.5 * (blocks[:, i] == blocks[:, j])).mean(axis=0)
    return [
        {"a": int(a), "b": int(bb), "t": float(tt), "p": float(pp), "p_holm": float(ph),
         "a_above_b": float(share)}
        for (a, bb), tt, pp, ph, share in zip(pairs, t, p, holm(p), better, strict=True)
    ]  # fmt: skip


def holm(p: np.ndarray) -> np.ndarray:
    """Holm's step-down adjustment of p-values for multiple comparisons (same order as p)."""
    p = np.asarray(p, dtype=np.float64)
    order = np.argsort(p)
    stepped = np.maximum.accumulate((len(p) - np.arange(len(p))) * p[order])
    out = np.empty_like(p)
    out[order] = np.minimum(stepped, 1.0)
    return out


def friedman_power(b: int, k: int, w: float, alpha: float = ALPHA) -> float:
    """Approximate power of Friedman's test with b blocks and k configurations when the
    population's Kendall's W is w: the statistic as noncentral χ² with λ = (b − 1)(k − 1)w."""
    critical = stats.chi2.isf(alpha, k - 1)
    return float(stats.ncx2.sf(critical, k - 1, (b - 1) * (k - 1) * w))


def participants_needed(k: int, w: float, power: float = POWER_TARGET) -> int:
    """The fewest blocks for which friedman_power reaches `power`."""
    return next(b for b in itertools.count(2) if friedman_power(b, k, w) >= power)


def power_note(b: int, k: int) -> dict:
    """The power this many participants gives, and how many 80% power needs, per effect."""
    return {
        label: {
            "kendalls_w": w,
            "power": friedman_power(b, k, w) if b >= 2 else 0.0,
            "participants_for_80pct": participants_needed(k, w),
        }
        for label, w in EFFECTS.items()
    }


def as_indices(rankings: Sequence[Sequence[str]], configs: Sequence[str]) -> np.ndarray:
    """Rankings of configuration names as an (n, k) index array."""
    index = {c: i for i, c in enumerate(configs)}
    return np.array([[index[c] for c in r] for r in rankings], dtype=np.int64).reshape(
        -1, len(configs)
    )
