"""What the rankings say, written as results.json and ratings.png.

Participants who failed an attention check (ranked the study's broken clip anywhere but last)
are left out, and the broken clips are dropped from every ranking. Then, per configuration:
the Plackett–Luce worth with a participant-bootstrap 95% interval (the headline: a batch
model, so the submission order does not matter), TrueSkill averaged over shuffled orders (the
dissertation's rating, with how much the order moves it), and the mean position. Whether the
configurations differ: Friedman's test on each participant's mean positions (participants are
the independent unit; a participant's rankings are repeated measures), Kendall's W, Conover's
pairwise tests with Holm's adjustment, and a power note with a warning below the participants
80% power needs for a moderate effect.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from simulator.files import atomic_write, write_json

from . import stats
from .store import Study, StudyError, load_responses


def attentive(study: Study, responses: list[dict]) -> tuple[list[dict], list[str]]:
    """The responses of participants who passed every attention check they met, and the
    participants who failed one."""
    failed = {
        r["participant"]
        for r in responses
        if r["scenario"] in study.attention and r["ranking"][-1] != study.attention[r["scenario"]]
    }
    return [r for r in responses if r["participant"] not in failed], sorted(failed)


def analyse(study: Study, responses: list[dict]) -> dict:
    """The numbers for results.json from the stored responses (clip ids -> configurations)."""
    if not responses:
        raise StudyError("no responses yet; participants rank clips with `study serve`")
    kept, failed = attentive(study, responses)
    if not kept:
        raise StudyError(f"all {len(failed)} participants failed an attention check")
    configs = list(study.settings["agents"])
    k = len(configs)
    names = [
        [study.configs[c] for c in r["ranking"] if c not in study.attention.values()] for r in kept
    ]
    rankings = stats.as_indices(names, configs)
    people = np.array([r["participant"] for r in kept])
    b = len(np.unique(people))
    mu, mu_sd, sigma = stats.trueskill_over_orders(rankings, k)
    worth = stats.plackett_luce(rankings, k)
    low, high = stats.plackett_luce_intervals(rankings, people, k)
    blocks = stats.block_positions(rankings, people, k)
    tests = {"friedman": None, "conover": []}
    if b >= 2:
        conover = stats.conover(blocks)
        tests = {
            "friedman": stats.friedman(blocks),
            "conover": [{**d, "a": configs[d["a"]], "b": configs[d["b"]]} for d in conover],
        }
    power = stats.power_note(b, k)
    needed = power["moderate"]["participants_for_80pct"]
    return {
        "responses": len(kept),
        "participants": b,
        "excluded_inattentive": len(failed),
        "warning": (
            f"only {b} participant(s): the tests have {power['moderate']['power']:.0%} power "
            f"for a moderate effect (Kendall's W 0.3); {needed} give 80%. Treat the results "
            "as a pilot."
            if b < needed
            else None
        ),
        "configurations": {
            c: {
                "plackett_luce_worth": float(worth[i]),
                "plackett_luce_95": [float(low[i]), float(high[i])],
                "trueskill_mu": float(mu[i]),
                "trueskill_mu_sd_over_orders": float(mu_sd[i]),
                "trueskill_sigma": float(sigma[i]),
                "mean_position": float(blocks[:, i].mean()),
                "rankings": len(rankings),
            }
            for i, c in enumerate(configs)
        },
        **tests,
        "power": power,
    }


def write_results(study_dir: Path, out: Path) -> dict:
    """Analyse a study's responses into OUT/results.json and OUT/ratings.png."""
    results = analyse(*load_responses(study_dir))
    out = Path(out)
    write_json(out / "results.json", results)
    fig = _figure(results)
    atomic_write(out / "ratings.png", lambda f: fig.savefig(f, format="png", dpi=120))
    return results


def _figure(results: dict) -> Figure:
    """Plackett–Luce worths with their 95% intervals, best at the top."""
    rows = sorted(results["configurations"].items(), key=lambda kv: kv[1]["plackett_luce_worth"])
    names = [name for name, _ in rows]
    worth = np.array([r["plackett_luce_worth"] for _, r in rows])
    low, high = np.array([r["plackett_luce_95"] for _, r in rows]).T
    fig = Figure(figsize=(7.0, 1.8 + 0.55 * len(rows)), layout="constrained")
    ax = fig.add_subplot()
    y = np.arange(len(rows))
    ax.errorbar(
        worth, y, xerr=np.maximum([worth - low, high - worth], 0.0), fmt="o", color="tab:blue",
        ecolor="tab:gray", capsize=5,
    )  # fmt: skip
    for (_, r), w, at in zip(rows, worth, y, strict=True):
        label = f"{w:.2f}   TrueSkill {r['trueskill_mu']:.1f}"
        ax.annotate(label, (w, at), xytext=(0, 7), textcoords="offset points", ha="center",
                    fontsize=9)  # fmt: skip
    ax.set_yticks(y, names)
    ax.set_ylim(-0.6, len(rows) - 0.4)
    ax.set_xlim(0.0, max(1.0 / len(rows) * 2, float(high.max()) * 1.1))
    ax.set_xlabel("Plackett–Luce worth: chance of being ranked most human-like (95% interval)")
    ax.grid(axis="x", alpha=0.3)
    f = results["friedman"]
    test = (
        f"Friedman χ² = {f['chi2']:.2f}, p = {f['p']:.3g}, W = {f['kendalls_w']:.2f}"
        if f
        else "no test"
    )
    title = f"{results['responses']} rankings by {results['participants']} participants; {test}"
    if results["warning"]:
        title += "\n(pilot: too few participants for the tests' power)"
    ax.set_title(title, fontsize=10)
    return fig
