"""Dataset statistics and the pictures of the dissertation's Figure 4.1 (and a class histogram).

Positions are drawn on the radar image: density of round starts and of every sample, per team.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.figure import Figure  # the object API: no pyplot state, no GUI backend
from PIL import Image

from model.data.labels import HORIZONS, MISSING, SAMPLE_RATE
from model.data.store import check_shards, load_shard, read_manifest
from model.movement import HEADINGS, N_CLASSES, STAND_STILL, decode
from simulator.files import write_json
from simulator.map import load_map

GRID = 128  # density bins across the 1024-px radar
STOOD = 10.0  # u/s: a player under this planar speed over the last 125 ms stood
AHEAD = SAMPLE_RATE // 2  # samples: where a player went in the 0.5 s after a label


def collect(folder: Path) -> dict:
    """Stream the shards once: starts, all positions (subsampled), alive counts, classes."""
    folder = Path(folder)
    check_shards(folder)  # a damaged shard is named before any figure is drawn
    manifest = read_manifest(folder)
    starts = {"CT": [], "T": []}
    everywhere = {"CT": [], "T": []}
    alive_at_start = {"CT": [], "T": []}
    classes = np.zeros(N_CLASSES, dtype=np.int64)
    persistence = np.zeros((2, 2, 2), dtype=np.int64)  # team, stood/moved, labels / still ones
    # team, [moving labels, those pointing against where the player went]
    against = np.zeros((2, 2), dtype=np.int64)
    for shard in manifest["shards"]:
        data = load_shard(folder / shard["file"])
        raw, alive, labels, tick = data["raw"], data["alive"], data["labels"], data["tick"]
        persistence += _persistence(raw, alive, labels, data["round"], tick)
        against += _against_path(raw, alive, labels, data["round"], tick)
        is_t = raw[..., 4] > 0.5
        first = tick == 0
        for team, mask in (("CT", ~is_t), ("T", is_t)):
            here = alive & mask
            starts[team].append(raw[first][here[first]][:, :2])
            everywhere[team].append(raw[::4][here[::4]][:, :2])
            alive_at_start[team].append(here[first].sum(axis=1))
        lab = labels[labels != MISSING]
        classes += np.bincount(lab, minlength=N_CLASSES)
    cat = {
        k: {t: np.concatenate(v[t]) if v[t] else np.zeros((0, 2)) for t in v}
        for k, v in (("starts", starts), ("everywhere", everywhere))
    }
    lengths = np.array([r["samples"] for r in manifest["rounds"]]) / 16.0
    return {
        "manifest": manifest,
        **cat,
        "classes": classes,
        "persistence": persistence,
        "against_path": against,
        "round_seconds": lengths,
        "alive_at_start": {
            t: np.concatenate(v) if v else np.zeros(0, int) for t, v in alive_at_start.items()
        },
    }


def _persistence(raw, alive, labels, rounds, tick) -> np.ndarray:
    """(team, stood / moved, [labels, "stand still" labels]) counts of the label 125 ms ahead
    by what the player did over the last 125 ms: how long the labels keep a stand or a run (a
    teacher's own rounds keep a stand; labels that say "go" and "stop" at random teach a
    model to dither)."""
    lag = HORIZONS[1]  # samples in 125 ms
    now, then = _pairs(rounds, tick, lag)
    speed = np.hypot(*np.moveaxis(raw[now, :, :2] - raw[then, :, :2], -1, 0)) * SAMPLE_RATE / lag
    label = labels[now, :, 1]
    known = alive[now] & alive[then] & (label != MISSING)
    out = np.zeros((2, 2, 2), dtype=np.int64)
    for team in (0, 1):
        for moved in (0, 1):
            here = known & ((raw[now, :, 4] > 0.5) == team) & ((speed >= STOOD) == moved)
            out[team, moved] = here.sum(), (here & (label == STAND_STILL)).sum()
    return out


def _against_path(raw, alive, labels, rounds, tick) -> np.ndarray:
    """(team, [moving t labels, those over 90° from where the player went in the next 0.5 s])
    of players that went somewhere (at least STOOD units/s on average). A teacher's own labels
    are its moves, so they point the other way only where it turns; in DAgger sets it counts
    how often the shadow tells the student to go back the way it came."""
    later, now = _pairs(rounds, tick, AHEAD)
    went = raw[later, :, :2] - raw[now, :, :2]
    label = labels[now, :, 0]
    went_far = np.hypot(went[..., 0], went[..., 1]) * SAMPLE_RATE / AHEAD >= STOOD
    moving = alive[now] & alive[later] & went_far & (label != MISSING) & (label != STAND_STILL)
    back = moving & ((HEADINGS[np.where(moving, label, STAND_STILL)] * went).sum(axis=-1) < 0)
    is_t = raw[now, :, 4] > 0.5
    return np.array(
        [[(moving & (is_t == team)).sum(), (back & (is_t == team)).sum()] for team in (0, 1)]
    )


def _pairs(rounds, tick, lag) -> tuple[np.ndarray, np.ndarray]:
    """Sample indices (later, earlier) `lag` samples apart in one round, evenly spaced."""
    later, earlier = np.arange(lag, len(tick)), np.arange(len(tick) - lag)
    step = np.diff(tick)[later - 1]
    even = (rounds[later] == rounds[earlier]) & (step > 0)
    even &= tick[later] - tick[earlier] == lag * step
    return later[even], earlier[even]


def write_stats(folder: Path, out: Path) -> dict:
    out.mkdir(parents=True, exist_ok=True)
    stats = collect(folder)
    world = load_map()
    for kind in ("starts", "everywhere"):
        _density(
            world,
            stats[kind],
            out / f"density_{kind}.png",
            "round starts" if kind == "starts" else "all positions",
        )
    _bars(out / "alive_at_start.png", stats["alive_at_start"])
    _hist(
        out / "round_lengths.png", stats["round_seconds"], "round length with both teams alive (s)"
    )
    _classes(out / "movement_classes.png", stats["classes"])
    summary = {
        **stats["manifest"]["counts"],
        "source": stats["manifest"]["source"],
        "round_seconds": {
            "mean": float(stats["round_seconds"].mean()),
            "median": float(np.median(stats["round_seconds"])),
        },
        "alive_at_start": {
            t: np.bincount(v, minlength=6).tolist() for t, v in stats["alive_at_start"].items()
        },
        "stand_still_fraction": float(stats["classes"][0] / max(stats["classes"].sum(), 1)),
        "jump_fraction": float(stats["classes"][49:].sum() / max(stats["classes"].sum(), 1)),
        "still_next": {
            team: {
                kind: float(n[1] / n[0]) if n[0] else None
                for kind, n in zip(("after_standing", "after_moving"), per_team, strict=True)
            }
            for team, per_team in zip(("CT", "T"), stats["persistence"], strict=True)
        },
        "against_path": {
            team: float(n[1] / n[0]) if n[0] else None
            for team, n in zip(("CT", "T"), stats["against_path"], strict=True)
        },
        "classes": stats["classes"].tolist(),
    }
    write_json(out / "summary.json", summary)
    return summary


def _density(world, points: dict, path: Path, title: str) -> None:
    radar = np.asarray(Image.open(world.nav.radar_file).convert("L"), dtype=float) / 255
    fig = Figure(figsize=(12, 6))
    axes = fig.subplots(1, 2)
    for ax, (team, cmap) in zip(axes, (("CT", "Blues"), ("T", "Oranges")), strict=True):
        px = world.to_radar(points[team]) if len(points[team]) else np.zeros((0, 2))
        h, _, _ = np.histogram2d(px[:, 1], px[:, 0], bins=GRID, range=[[0, 1024], [0, 1024]])
        ax.imshow(radar, cmap="gray", extent=(0, 1024, 1024, 0))
        masked = np.ma.masked_where(h == 0, np.log1p(h))
        ax.imshow(masked, cmap=cmap, extent=(0, 1024, 1024, 0), alpha=0.85)
        ax.set_title(f"{team}: {title} ({len(px)} points)")
        ax.axis("off")
    fig.tight_layout()
    fig.savefig(path, dpi=100)


def _bars(path: Path, alive: dict) -> None:
    fig = Figure(figsize=(6, 4))
    ax = fig.subplots()
    for k, (team, colour) in enumerate((("CT", "tab:blue"), ("T", "tab:orange"))):
        counts = np.bincount(alive[team], minlength=6)[1:6]
        ax.bar(np.arange(1, 6) + (k - 0.5) * 0.4, counts, width=0.4, color=colour, label=team)
    ax.set(xlabel="players alive at the start", ylabel="rounds", title="alive at start")
    ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=100)


def _hist(path: Path, values: np.ndarray, xlabel: str) -> None:
    fig = Figure(figsize=(6, 4))
    ax = fig.subplots()
    ax.hist(values, bins=40, range=(0, 40), color="tab:gray")
    ax.set(xlabel=xlabel, ylabel="rounds", title=f"{len(values)} rounds")
    fig.tight_layout()
    fig.savefig(path, dpi=100)


def _classes(path: Path, classes: np.ndarray) -> None:
    fig = Figure(figsize=(12, 4))
    ax = fig.subplots()
    stature_colours = ("tab:blue", "tab:green", "tab:red")  # run, walk, crouch
    colours = ["k"] + [stature_colours[decode(c).stature] for c in range(1, N_CLASSES)]
    ax.bar(np.arange(N_CLASSES), classes / max(classes.sum(), 1), color=colours)
    ax.set_yscale("log")
    ax.set(
        xlabel="movement class (0 still; then 16 directions × run/walk/crouch; 49+ jumping)",
        ylabel="fraction of labels",
        title="movement classes (blue run, green walk, red crouch)",
    )
    fig.tight_layout()
    fig.savefig(path, dpi=100)
