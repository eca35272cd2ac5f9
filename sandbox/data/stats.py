"""Dataset statistics and the pictures of the dissertation's Figure 4.1 (and a class histogram).

Positions are drawn on the radar image: density of round starts and of every sample, per team.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.figure import Figure  # the object API: no pyplot state, no GUI backend
from PIL import Image

from model.data.labels import MISSING
from model.data.store import check_shards, load_shard, read_manifest
from model.movement import N_CLASSES, decode
from simulator.files import write_json
from simulator.map import load_map

GRID = 128  # density bins across the 1024-px radar


def collect(folder: Path) -> dict:
    """Stream the shards once: starts, all positions (subsampled), alive counts, classes."""
    folder = Path(folder)
    check_shards(folder)  # a damaged shard is named before any figure is drawn
    manifest = read_manifest(folder)
    starts = {"CT": [], "T": []}
    everywhere = {"CT": [], "T": []}
    alive_at_start = {"CT": [], "T": []}
    classes = np.zeros(N_CLASSES, dtype=np.int64)
    for shard in manifest["shards"]:
        data = load_shard(folder / shard["file"])
        raw, alive, labels, tick = data["raw"], data["alive"], data["labels"], data["tick"]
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
        "round_seconds": lengths,
        "alive_at_start": {
            t: np.concatenate(v) if v else np.zeros(0, int) for t, v in alive_at_start.items()
        },
    }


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
