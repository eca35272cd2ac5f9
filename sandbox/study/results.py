"""What the rankings say: a TrueSkill rating per configuration (each ranking is one
free-for-all match, ranks = positions) with its mean ± sd, and whether the configurations'
rank positions differ (Kruskal–Wallis over all of them, then Dunn's pairwise test with Holm's
adjustment for the number of pairs), written as results.json and ratings.png.
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import trueskill
from matplotlib.figure import Figure
from scipy import stats

from simulator.files import atomic_write, write_json

from .store import RESPONSES_FILE, ResponseStore, Study, StudyError


def rate(rankings: Sequence[Sequence[str]]) -> dict[str, trueskill.Rating]:
    """TrueSkill ratings from rankings of configurations (best first), applied in order. No
    draws: a participant must order every clip."""
    env = trueskill.TrueSkill(draw_probability=0.0)
    ratings: dict[str, trueskill.Rating] = {}
    for ranking in rankings:
        teams = [(ratings.get(c, env.create_rating()),) for c in ranking]
        for config, (new,) in zip(ranking, env.rate(teams, ranks=range(len(ranking))), strict=True):
            ratings[config] = new
    return ratings


def holm(p: np.ndarray) -> np.ndarray:
    """Holm's step-down adjustment of p-values for multiple comparisons (same order as p)."""
    p = np.asarray(p, dtype=np.float64)
    order = np.argsort(p)
    stepped = np.maximum.accumulate((len(p) - np.arange(len(p))) * p[order])
    out = np.empty_like(p)
    out[order] = np.minimum(stepped, 1.0)
    return out


def dunn(groups: Sequence[np.ndarray]) -> list[dict]:
    """Dunn's test for every pair (a, b) of groups: the difference of their mean ranks in the
    pooled sample over its tie-corrected standard error (z < 0: a's values are lower, for rank
    positions a is judged more human-like), a two-sided normal p and Holm's adjusted p. The
    post-hoc test that goes with Kruskal–Wallis: it ranks the same pooled sample."""
    sizes = np.array([len(g) for g in groups])
    ranks = stats.rankdata(np.concatenate(groups))
    n = len(ranks)
    mean_ranks = np.array([r.mean() for r in np.split(ranks, np.cumsum(sizes)[:-1])])
    _, ties = np.unique(ranks, return_counts=True)
    spread = n * (n + 1) / 12.0 - np.sum(ties**3 - ties) / (12.0 * (n - 1))
    pairs = list(itertools.combinations(range(len(groups)), 2))
    i, j = np.array(pairs).T
    z = (mean_ranks[i] - mean_ranks[j]) / np.sqrt(spread * (1.0 / sizes[i] + 1.0 / sizes[j]))
    p = 2.0 * stats.norm.sf(np.abs(z))
    return [
        {"a": int(a), "b": int(b), "z": float(zz), "p": float(pp), "p_holm": float(ph)}
        for (a, b), zz, pp, ph in zip(pairs, z, p, holm(p), strict=True)
    ]


def analyse(study: Study, responses: list[dict]) -> dict:
    """The numbers for results.json from the stored responses (clip ids -> configurations)."""
    if not responses:
        raise StudyError("no responses yet; participants rank clips with `study serve`")
    rankings = [[study.configs[c] for c in r["ranking"]] for r in responses]
    configs = list(study.settings["agents"])
    ratings = rate(rankings)
    positions = {c: [] for c in configs}
    for ranking in rankings:
        for place, config in enumerate(ranking, start=1):
            positions[config].append(place)
    groups = [np.array(positions[c], dtype=np.float64) for c in configs]
    kruskal = stats.kruskal(*groups)
    return {
        "responses": len(responses),
        "participants": len({r["participant"] for r in responses}),
        "configurations": {
            c: {
                "mu": ratings[c].mu,
                "sigma": ratings[c].sigma,
                "mean_position": float(g.mean()),
                "rankings": len(g),
            }
            for c, g in zip(configs, groups, strict=True)
        },
        "kruskal_wallis": {"H": float(kruskal.statistic), "p": float(kruskal.pvalue)},
        "dunn": [{**d, "a": configs[d["a"]], "b": configs[d["b"]]} for d in dunn(groups)],
    }


def write_results(study_dir: Path, out: Path) -> dict:
    """Analyse a study's responses into OUT/results.json and OUT/ratings.png."""
    study = Study.load(study_dir)
    path = Path(study_dir) / RESPONSES_FILE
    if not path.is_file():
        raise StudyError(f"no responses in {study_dir} yet ({RESPONSES_FILE} is missing)")
    results = analyse(study, ResponseStore(path).all())
    out = Path(out)
    write_json(out / "results.json", results)
    fig = _figure(results)
    atomic_write(out / "ratings.png", lambda f: fig.savefig(f, format="png", dpi=120))
    return results


def _figure(results: dict) -> Figure:
    """Ratings as points with ±1 sd bars, best at the top."""
    rows = sorted(results["configurations"].items(), key=lambda kv: kv[1]["mu"])
    names = [name for name, _ in rows]
    mu = np.array([r["mu"] for _, r in rows])
    sd = np.array([r["sigma"] for _, r in rows])
    fig = Figure(figsize=(7.0, 1.6 + 0.55 * len(rows)), layout="constrained")
    ax = fig.add_subplot()
    y = np.arange(len(rows))
    ax.errorbar(mu, y, xerr=sd, fmt="o", color="tab:blue", ecolor="tab:gray", capsize=5)
    for m, s, at in zip(mu, sd, y, strict=True):
        ax.annotate(
            f"{m:.1f} ± {s:.1f}",
            (m, at),
            xytext=(0, 7),
            textcoords="offset points",
            ha="center",
            fontsize=9,
        )
    ax.set_yticks(y, names)
    ax.set_ylim(-0.6, len(rows) - 0.4)
    ax.set_xlabel("TrueSkill rating of human-likeness (mean ± sd)")
    ax.grid(axis="x", alpha=0.3)
    kw = results["kruskal_wallis"]
    ax.set_title(
        f"{results['responses']} rankings by {results['participants']} participants; "
        f"Kruskal–Wallis H = {kw['H']:.2f}, p = {kw['p']:.3g}",
        fontsize=10,
    )
    return fig
