"""The evaluation report: OUT/report.html with the PNG figures beside it, laid out like the
dissertation's Tables 7.1, 7.2 and 7.6 (its numbers, SPEC §8, next to ours) and Figures 7.3,
7.5, 7.6, 7.7 and 7.9. Built from metrics.json and distributions.npz alone, so it can be
redrawn without touching a trace.
"""

from __future__ import annotations

import html
import json
from collections.abc import Sequence
from pathlib import Path

import numpy as np
from matplotlib.colors import LogNorm
from matplotlib.figure import Figure
from PIL import Image

from simulator.files import atomic_write
from simulator.map import load_map

from .agents import LEARNED, REFERENCE
from .motion import STALL_HEADWAY, STALL_SECONDS, STILL_SPEED
from .occupancy import GRID
from .scores import BASELINE_ORDER
from .teamwork import FLANKS, SPREADS

# SPEC §8: (median, IQR) or a bare value where the dissertation gives none
PAPER_EMD = {  # occupancy, kill locations, lifetimes, shots per kill
    "MLMove": ((8.2, 0.5), (6.7, 0.1), (4.9, 0.4), (2.1, 0.1)),
    "RuleMove": ((14.7, 1.7), (15.4, 0.7), (7.8, 0.0), (5.6, 0.0)),
    "GameBot": ((15.2, 0.3), (16.4, 0.7), (1.1, 0.0), (4.9, 0.2)),
    "no attention": ((10.3, None), (8.2, None), (4.6, None), (2.2, None)),
    "with history": ((11.8, None), (7.4, None), (7.7, None), (1.2, None)),
}
PAPER_TEAMWORK = {"MLMove": (27, 13), "RuleMove": (55, 42), "GameBot": (58, 87)}  # offense, def.
PAPER_TRAJECTORY = {  # minJADE, minJFDE
    "ground_truth": (42, 61),
    "MLMove": (117, 186),
    "stand_still": (162, 276),
    "starting_command": (217, 437),
    "nearest_neighbour": (387, 477),
}
PAPER_LATENCY_MS = (6.9, 0.6)  # default 4 layers × 1 head, one Xeon 8375C core, LibTorch
EMD_METRICS = (
    ("occupancy_emd", "map occupancy"),
    ("kill_location_emd", "kill locations"),
    ("lifetime_wasserstein", "lifetimes"),
    ("shots_per_kill_wasserstein", "shots per kill"),
)
BASELINE_NAMES = {
    "ground_truth": "ground-truth command",
    "stand_still": "stand still",
    "starting_command": "starting command",
    "nearest_neighbour": "nearest neighbour",
}
TEAMS = ("CT", "T")


def paper_name(config: dict) -> str | None:
    """The dissertation's name for a configuration: by source, and for the learned model by
    its ablation flags (other architectures compare with MLMove)."""
    if config["source"] == LEARNED:
        model = config.get("model") or {}
        if model.get("no_attention"):
            return "no attention"
        return "with history" if model.get("history") else "MLMove"
    return {"rulemove": "RuleMove", "gamebot": "GameBot"}.get(config["source"])


# --- formatting -----------------------------------------------------------------------------
def _fmt(summary: dict, digits: int = 1) -> str:
    """median ± IQR, or a dash where nothing was defined."""
    if summary["median"] is None:
        return "–"
    return f"{summary['median']:.{digits}f} ± {summary['iqr']:.{digits}f}"


def _times(text: str, ratio: float | None) -> str:
    """A distance with its multiple of the noise floor's, where there is one."""
    return text if ratio is None else f"{text} ({ratio:.2f}×)"


def _paper(value, digits: int = 1) -> str:
    if value is None:
        return ""
    median, iqr = value if isinstance(value, tuple) else (value, None)
    text = f"{median:.{digits}f}" + ("" if iqr is None else f" ± {iqr:.{digits}f}")
    return f'<span class="paper">paper {text}</span>'


def _table(head: Sequence[str], rows: Sequence[Sequence[str]], caption: str) -> str:
    """Cells are trusted HTML (escaped by the callers)."""
    th = "".join(f"<th>{h}</th>" for h in head)
    body = "".join("<tr>" + "".join(f"<td>{c}</td>" for c in row) + "</tr>" for row in rows)
    return f"<table><caption>{caption}</caption><tr>{th}</tr>{body}</table>"


# --- tables ---------------------------------------------------------------------------------
def emd_table(metrics: dict) -> str:
    rows = []
    for label, config in metrics["configurations"].items():
        paper = PAPER_EMD.get(paper_name(config) or "")
        cells = [html.escape(label)]
        for k, (name, _) in enumerate(EMD_METRICS):
            cells.append(_fmt(config["summary"][name]) + (_paper(paper[k]) if paper else ""))
        rows.append(cells)
    return _table(
        ["configuration", *(title for _, title in EMD_METRICS)],
        rows,
        "Table 7.1 — distance to the reference (EMD in radar cells; Wasserstein in s and "
        "shots), median ± IQR over iterations",
    )


def fidelity_table(metrics: dict) -> str:
    """Distances to the reference as multiples of the noise floor (when there is one)."""
    floor = metrics.get("noise_floor")
    if not floor:
        return ""
    rows = []
    for label, ratios in floor["ratios"].items():
        name = f"{label} (noise floor)" if label == floor["label"] else label
        cells = ["–" if ratios[m] is None else f"{ratios[m]:.2f}×" for m, _ in EMD_METRICS]
        rows.append([html.escape(name), *cells])
    return _table(
        ["configuration", *(title for _, title in EMD_METRICS)],
        rows,
        "Fidelity — each distance of Table 7.1 divided by the noise floor's: the "
        f"{html.escape(floor['label'])} played with other seeds than the reference's, i.e. how "
        "far the teacher is from itself (1× = as close as that; medians over iterations)",
    )


def teamwork_table(metrics: dict) -> str:
    rows = []
    for label, config in metrics["configurations"].items():
        s = config["summary"]
        paper = PAPER_TEAMWORK.get(paper_name(config) or "")
        mistakes = config["entries"]["mistake_rounds"]
        rows.append(
            [
                html.escape(label),
                _fmt(s["flank_error"], 0) + (_paper(paper[0], 0) if paper else ""),
                _fmt(s["spread_error"], 0) + (_paper(paper[1], 0) if paper else ""),
                _fmt(mistakes[0], 0),
                _fmt(mistakes[1], 0),
            ]
        )
    ref = metrics["reference"]["entries"]["mistake_rounds"]
    rows.append([REFERENCE, "", "", _fmt(ref[0], 0), _fmt(ref[1], 0)])
    return _table(
        [
            "configuration",
            "offense (flanks) abs % error",
            "defense (spreads) abs % error",
            "rounds with A mistakes",
            "rounds with B mistakes",
        ],
        rows,
        "Table 7.2 — teamwork: abs % error of the rounds reaching each flank / spread "
        "configuration against the reference (median ± IQR over configurations and "
        "iterations), and rounds with positioning mistakes (median ± IQR over iterations)",
    )


def trajectory_table(metrics: dict) -> str:
    results = metrics["trajectory"]
    learned = [
        (label, c) for label, c in metrics["configurations"].items() if c["source"] == LEARNED
    ]
    order = [("ground_truth", None), *learned, *((b, None) for b in BASELINE_ORDER[1:])]
    rows = []
    for name, config in order:
        if name not in results:
            continue
        # the dissertation gives no rollout errors for the ablations
        paper = PAPER_TRAJECTORY.get(name if config is None else paper_name(config))
        r = results[name]
        rows.append(
            [
                html.escape(BASELINE_NAMES.get(name, name)),
                _fmt(r["min_jade"], 0) + (_paper(paper[0], 0) if paper else ""),
                _fmt(r["min_jfde"], 0) + (_paper(paper[1], 0) if paper else ""),
                str(r["windows"]),
            ]
        )
    if not rows:
        return ""
    return _table(
        ["policy", "minJADE", "minJFDE", "windows"],
        rows,
        f"Table 7.6 — 5 s rollouts (k = 6) from {metrics['rollout_rounds']} reference "
        "rounds in the simplified world, world units, median ± IQR over windows",
    )


def outcome_table(metrics: dict) -> str:
    entries = [(label, c["summary"]) for label, c in metrics["configurations"].items()]
    entries.append((REFERENCE, metrics["reference"]["summary"]))
    rows = [
        [
            html.escape(label),
            _fmt(_scaled(s["ct_win"], 100), 0),
            _fmt(s["round_length"]),
            _fmt(s["kills_per_round"], 2),
        ]
        for label, s in entries
    ]
    return _table(
        ["configuration", "CT win %", "round length (s)", "kills per round"],
        rows,
        "Outcomes (per-iteration means, median ± IQR over iterations)",
    )


def movement_table(metrics: dict) -> str:
    """How players move beside how the reference's move: speed distance (and its multiple of
    the noise floor's, when there is one), share of time standing and mean stop, per team."""
    if "still_share" not in metrics["reference"]["entries"]:
        return ""  # scored before these metrics existed
    ratios = (metrics.get("noise_floor") or {}).get("ratios", {})
    columns = {"still_share": _percent(0), "stop_seconds": _digits(2)}
    headers = ["CT standing %", "T standing %", "CT mean stop (s)", "T mean stop (s)"]
    if "stalled_seconds" in metrics["reference"]["entries"]:  # scored since session 45
        columns["stalled_seconds"] = _digits(2)
        headers += ["CT stalled (s/round)", "T stalled (s/round)"]
    if "stature_switches" in metrics["reference"]["entries"]:  # scored since session 46
        columns["stature_switches"] = _digits(1)
        headers += ["CT stature switches", "T stature switches"]
    rows = []
    for label, config in _with_reference(metrics):
        speed = config["summary"].get("speed_wasserstein")
        ratio = ratios.get(label, {}).get("speed_wasserstein")
        cells = ["" if speed is None else _times(_fmt(speed), ratio)]
        cells += _entry_cells(config, columns)
        rows.append([html.escape(label), *cells])
    return _table(
        ["configuration", "speed distance (units/s)", *headers],
        rows,
        "Movement — CT + T 1-D Wasserstein distance of living players' speeds to the "
        "reference's (× the noise floor's), the share of living time spent standing (under "
        f"{STILL_SPEED:g} units/s), the mean length of a stop, and seconds per round spent "
        f"pressing movement keys without getting {STALL_HEADWAY:g} units in "
        f"{STALL_SECONDS:g} s (stalled at a wall), and changes between running, walking and "
        "crouching per 100 pairs of moving decisions; median ± IQR over iterations",
    )


def balance_table(metrics: dict) -> str:
    """Each team's share of living time spent in A rounds (the weight the pooled occupancy
    gives the A rounds against the B rounds) and how long the CTs take to end a round once
    every T is dead, per bombsite, beside the reference's."""
    if "cleared_seconds" not in metrics["reference"]["entries"]:
        return ""  # scored before these metrics existed
    columns = {"site_time_share": _percent(1), "cleared_seconds": _digits(1)}
    rows = [
        [html.escape(label), *_entry_cells(config, columns)]
        for label, config in _with_reference(metrics)
    ]
    return _table(
        [
            "configuration",
            "CT time in A rounds %",
            "T time in A rounds %",
            "A: last T death to end (s)",
            "B: last T death to end (s)",
        ],
        rows,
        "Bombsite balance — each team's share of living time spent in A rounds, and the mean "
        "seconds from the last T's death to the round's end (defuse or explosion) in the "
        "rounds every T dies; median ± IQR over iterations",
    )


def _with_reference(metrics: dict) -> list[tuple[str, dict]]:
    return [*metrics["configurations"].items(), (REFERENCE, metrics["reference"])]


def _entry_cells(config: dict, columns: dict) -> list[str]:
    """One cell per entry of each vector metric, formatted by its column's function."""
    return [fmt(e) for name, fmt in columns.items() for e in config["entries"][name]]


def _percent(digits: int):
    return lambda entry: _fmt(_scaled(entry, 100), digits)


def _digits(digits: int):
    return lambda entry: _fmt(entry, digits)


OCCUPANCY_SPLITS = {  # vector occupancy metrics and their columns, in the table's order
    "side_occupancy_emd": ["all: CT", "all: T"],
    "site_occupancy_emd": ["A: CT", "A: T", "B: CT", "B: T"],
    "phase_occupancy_emd": ["CT while a T lives", "CT after the last T"],
}


def site_table(metrics: dict) -> str:
    """Occupancy EMD per team, over all rounds and per bombsite: which side and which site's
    rounds carry the pooled figure. Splits a run was scored without are left out."""
    configurations = metrics["configurations"].items()
    splits = [
        name for name in OCCUPANCY_SPLITS if all(name in c["entries"] for _, c in configurations)
    ]
    if not splits:
        return ""
    ratios = (metrics.get("noise_floor") or {}).get("ratios", {})
    rows = []
    for label, config in configurations:
        cells = []
        for name in splits:
            entries = config["entries"][name]
            multiples = ratios.get(label, {}).get(name) or [None] * len(entries)
            cells += [_times(_fmt(e, 2), m) for e, m in zip(entries, multiples, strict=True)]
        rows.append([html.escape(label), *cells])
    return _table(
        ["configuration", *(column for name in splits for column in OCCUPANCY_SPLITS[name])],
        rows,
        "Occupancy by side, bombsite and phase — each team's map-occupancy EMD to the "
        "reference, over all rounds, within the rounds played at each site, and the CTs' "
        "within the ticks before and after the last T's death (radar cells; × the noise "
        "floor's), median ± IQR over iterations",
    )


def _scaled(summary: dict, factor: float) -> dict:
    if summary["median"] is None:
        return summary
    return {**summary, "median": summary["median"] * factor, "iqr": summary["iqr"] * factor}


# --- figures --------------------------------------------------------------------------------
def _radar_axes(ax, world) -> None:
    """The radar, darkened so that the colours on top stand out, without axes."""
    radar = np.asarray(Image.open(world.nav.radar_file).convert("L"), dtype=float) / 255
    size = world.nav.radar_size
    ax.imshow(radar * 0.6, cmap="gray", vmin=0, vmax=1, extent=(0, size, size, 0))
    ax.axis("off")


def heatmaps(world, grids: dict[str, np.ndarray], title: str) -> Figure:
    """Rows CT and T, a column per label: each panel's share of its team's total on a log
    colour scale shared along the row, over the radar."""
    size = world.nav.radar_size
    fig = Figure(figsize=(3.2 * len(grids), 6.8), layout="constrained")
    axes = fig.subplots(2, len(grids), squeeze=False)
    for row, team in enumerate(TEAMS):
        shares = {k: g[row] / max(g[row].sum(), 1e-12) for k, g in grids.items()}
        positive = np.concatenate([s[s > 0] for s in shares.values()])
        top = positive.max() if len(positive) else 1.0
        norm = LogNorm(vmin=max(positive.min() if len(positive) else 0, top * 1e-4), vmax=top)
        for col, (label, share) in enumerate(shares.items()):
            ax = axes[row, col]
            _radar_axes(ax, world)
            cells = np.ma.masked_equal(share.reshape(GRID, GRID), 0)
            image = ax.imshow(cells, cmap="rainbow", norm=norm, extent=(0, size, size, 0))
            ax.set_title(f"{label} — {team}", fontsize=10)
        fig.colorbar(image, ax=axes[row, :].tolist(), shrink=0.8, label=f"{team} share (log)")
    fig.suptitle(title)
    return fig


def kill_maps(world, grids: dict[str, np.ndarray]) -> Figure:
    """Rows CT and T killers, a column per label: a disc per grid cell with kills, its area
    proportional to the cell's share of the panel's kills on a scale shared along the row
    (kills are too sparse to shade cells)."""
    fig = Figure(figsize=(3.2 * len(grids), 6.8), layout="constrained")
    axes = fig.subplots(2, len(grids), squeeze=False)
    cell = world.nav.radar_size / GRID
    for row, (team, colour) in enumerate(zip(TEAMS, ("tab:cyan", "tab:orange"), strict=True)):
        shares = {k: g[row] / max(g[row].sum(), 1) for k, g in grids.items()}
        top = max(s.max() for s in shares.values()) or 1.0
        for col, (label, share) in enumerate(shares.items()):
            ax = axes[row, col]
            _radar_axes(ax, world)
            at = np.flatnonzero(share)
            r, c = np.divmod(at, GRID)
            ax.scatter(
                (c + 0.5) * cell,
                (r + 0.5) * cell,
                s=150 * share[at] / top,
                c=colour,
                edgecolors="white",
                linewidths=0.4,
                alpha=0.85,
            )
            kills = int(grids[label][row].sum())
            ax.set_title(f"{label} — {team} killers ({kills} kills)", fontsize=10)
    fig.suptitle("kill locations (disc area: share of the panel's kills in that cell)")
    return fig


def histograms(
    values: dict[str, np.ndarray], reference: np.ndarray, bins: np.ndarray, xlabel: str
) -> Figure:
    """One panel per configuration: its histogram (density) and the reference's outline;
    values beyond the last bin count in it."""
    fig = Figure(figsize=(3.6 * len(values), 3.2), layout="constrained")
    axes = fig.subplots(1, len(values), squeeze=False, sharey=True)[0]
    clip = bins[-1] - 1e-9
    ref = np.minimum(reference, clip)
    for ax, (label, v) in zip(axes, values.items(), strict=True):
        ax.hist(
            np.minimum(v, clip), bins=bins, density=True, color="tab:blue", alpha=0.7, label=label
        )
        ax.hist(ref, bins=bins, density=True, histtype="step", color="k", lw=1.5, label=REFERENCE)
        ax.legend(fontsize=8)
        ax.set_title(f"{label} (n = {len(v)})", fontsize=10)
        ax.set_xlabel(xlabel)
    axes[0].set_ylabel("density")
    return fig


def teamwork_bars(metrics: dict) -> Figure:
    """Abs % error per flank (F1–F5) and spread (S1–S6) configuration: median bars with
    ±IQR/2 whiskers; "n/a" under configurations the reference never reaches."""
    configs = metrics["configurations"]
    fig = Figure(figsize=(11, 3.6), layout="constrained")
    axes = fig.subplots(1, 2, width_ratios=(5, 6))
    width = 0.8 / len(configs)
    for ax, (metric, names, side) in zip(
        axes,
        (("flank_error", FLANKS, "offense"), ("spread_error", SPREADS, "defense")),
        strict=True,
    ):
        x = np.arange(len(names))
        defined = np.zeros(len(names), dtype=bool)
        for k, (label, config) in enumerate(configs.items()):
            entries = config["entries"][metric]
            median = np.array([np.nan if e["median"] is None else e["median"] for e in entries])
            half = np.nan_to_num([np.nan if e["iqr"] is None else e["iqr"] / 2 for e in entries])
            defined |= np.isfinite(median)
            offset = (k - (len(configs) - 1) / 2) * width
            ax.bar(x + offset, median, width, yerr=half, capsize=3, label=label)
        ticks = [c.name if ok else f"{c.name}\nn/a" for c, ok in zip(names, defined, strict=True)]
        ax.set_xticks(x, ticks)
        ax.set(ylabel="abs % error", title=f"{side}: rounds reaching each configuration")
    axes[0].legend(fontsize=8)
    return fig


def _save(fig: Figure, path: Path) -> None:
    atomic_write(path, lambda f: fig.savefig(f, format="png", dpi=90))


def draw_figures(out: Path, metrics: dict, dist: dict[str, np.ndarray]) -> list[tuple[str, str]]:
    """Write the figures into out; returns (file name, caption) pairs."""
    world = load_map()
    labels = [REFERENCE, *metrics["configurations"]]
    figures = [
        (
            "occupancy.png",
            "Figure 7.3 — map occupancy per team",
            heatmaps(world, {k: dist[f"{k}/occupancy"] for k in labels}, "map occupancy"),
        ),
        (
            "kills.png",
            "Figure 7.5 — kill locations (the killer's position) per team",
            kill_maps(world, {k: dist[f"{k}/kills"] for k in labels}),
        ),
        (
            "lifetimes.png",
            "Figure 7.6 — player lifetimes (s, capped at 40)",
            histograms(
                {k: dist[f"{k}/lifetimes"] for k in labels[1:]},
                dist[f"{REFERENCE}/lifetimes"],
                np.arange(0, 42, 2.0),
                "lifetime (s)",
            ),
        ),
        (
            "shots_per_kill.png",
            "Figure 7.7 — shots per kill of players with a kill (30+ in the last bin)",
            histograms(
                {k: dist[f"{k}/shots_per_kill"] for k in labels[1:]},
                dist[f"{REFERENCE}/shots_per_kill"],
                np.arange(0, 32, 2.0),
                "shots per kill",
            ),
        ),
        ("teamwork.png", "Figure 7.9 — teamwork errors", teamwork_bars(metrics)),
    ]
    for name, _, fig in figures:
        _save(fig, Path(out) / name)
    return [(name, caption) for name, caption, _ in figures]


# --- the page -------------------------------------------------------------------------------
STYLE = """
body { font-family: sans-serif; margin: 2em; max-width: 1500px; }
table { border-collapse: collapse; margin: 1em 0 2em; }
caption { text-align: left; font-weight: bold; padding-bottom: .4em; max-width: 60em; }
th, td { border: 1px solid #ccc; padding: .3em .7em; text-align: left; vertical-align: top; }
.paper { display: block; color: #777; font-size: 85%; }
figure { margin: 1em 0 2em; } figure img { max-width: 100%; }
"""


def _latency(latency: dict) -> str:
    """One-thread latency of a 10-player query: the default architecture (the paper's) and,
    when measured, the evaluated checkpoint."""
    parts = []
    checkpoint = latency.get("checkpoint") or {}
    for name, q in (
        ("default architecture", latency.get("ten_players")),
        (f"checkpoint {checkpoint.get('path', '')}", checkpoint.get("ten_players")),
    ):
        if q:
            parts.append(
                f"{html.escape(name)}: {q['median_ms']:.2f} ± {q['iqr_ms']:.2f} ms (p1/p10/p90/"
                f"p99 {q['p1_ms']:.2f}/{q['p10_ms']:.2f}/{q['p90_ms']:.2f}/{q['p99_ms']:.2f})"
            )
    return "; ".join(parts) or "not measured"


def header(metrics: dict) -> str:
    paper = f"paper {PAPER_LATENCY_MS[0]} ± {PAPER_LATENCY_MS[1]} ms (LibTorch, Xeon 8375C)"
    play, m = metrics["play"], metrics
    items = [
        f"model latency, one thread, median ± IQR: {_latency(m['latency'])}; {paper}",
        f"{m['scenarios']} scenarios × {m['iterations']} iterations per configuration; "
        f"reference: {html.escape(m['reference_source'])} ({m['reference_rounds']} rounds)",
        f"metrics on traces resampled to {m['metric_rate_hz']} Hz; load average (1, 5, 15 "
        f"min) at the end: {m['load_average']}",
        f"this call played {play['played']} rounds and skipped {play['skipped']} in "
        f"{play['wall_s']:.0f} s on {play['workers']} worker(s)",
    ]
    return "<ul>" + "".join(f"<li>{i}</li>" for i in items) + "</ul>"


def build_report(out: Path) -> Path:
    """Read out/metrics.json and out/distributions.npz; write the figures and report.html."""
    out = Path(out)
    metrics = json.loads((out / "metrics.json").read_text())
    with np.load(out / "distributions.npz") as data:
        dist = {k: data[k] for k in data.files}
    figures = draw_figures(out, metrics, dist)
    body = [
        "<h1>MLMove evaluation</h1>",
        header(metrics),
        emd_table(metrics),
        fidelity_table(metrics),
        site_table(metrics),
        teamwork_table(metrics),
        trajectory_table(metrics),
        outcome_table(metrics),
        movement_table(metrics),
        balance_table(metrics),
        *(
            f'<figure><img src="{name}" alt="{caption}"><figcaption>{caption}</figcaption></figure>'
            for name, caption in figures
        ),
    ]
    page = (
        '<!doctype html><html><head><meta charset="utf-8"><title>MLMove evaluation</title>'
        f"<style>{STYLE}</style></head><body>{''.join(body)}</body></html>"
    )
    path = out / "report.html"
    atomic_write(path, lambda f: f.write(page.encode()))
    return path
