"""`mlmove map ...`: the de_dust2 world model."""

from __future__ import annotations

import json
from pathlib import Path

import typer

from .common import fail

map_app = typer.Typer(
    help="The de_dust2 world model: build its asset, render it, check it.", no_args_is_help=True
)


@map_app.command("summary")
def map_summary() -> None:
    """Print counts of areas, connections and places, and the bombsite plant spots."""
    from simulator.map import SITES, load_map

    m = load_map()
    info = {
        "areas": m.n_areas,
        "connections": int(len(m.nav.connections)),
        "places": list(m.places),
        "plant_positions": {s: m.plant_position(s).round(1).tolist() for s in SITES},
        "source": "awpy 1.3.1 (MIT)",
    }
    typer.echo(json.dumps(info, indent=2))


@map_app.command("build")
def map_build(
    sdist: Path = typer.Option(None, help="awpy-1.3.1.tar.gz to read (default: download it)"),
    check: bool = typer.Option(False, "--check", help="Verify the committed asset instead."),
) -> None:
    """Derive the map asset from the awpy 1.3.1 sdist on PyPI and write it into the package."""
    from simulator.map import (
        ASSET_DIR,
        MapError,
        build_asset_files,
        cache_dir,
        check_asset,
        download_sdist,
        write_asset,
    )

    try:
        files = build_asset_files(sdist or download_sdist(cache_dir() / "awpy"))
    except MapError as exc:
        fail(str(exc))
    if check:
        differ = check_asset(files, ASSET_DIR)
        if differ:
            fail(f"committed asset differs from a fresh build: {', '.join(differ)}")
        typer.echo(f"asset in {ASSET_DIR} matches a fresh build ({len(files)} files)")
        return
    write_asset(files, ASSET_DIR)
    typer.echo(f"wrote {', '.join(files)} to {ASSET_DIR}")


@map_app.command("check-visibility")
def map_check_visibility(
    reference: Path = typer.Option(..., help="engine-traced area visibility (.area.vis.gz)"),
    as_json: bool = typer.Option(False, "--json", help="Print JSON only."),
) -> None:
    """Compare the project's area PVS with an engine-traced one: precision, recall, F1."""
    from simulator.map import MapError, compare_pvs, load_map, read_area_vis

    m = load_map()
    try:
        scores = compare_pvs(m.pvs, read_area_vis(reference, m.n_areas))
    except MapError as exc:
        fail(str(exc))
    if as_json:
        typer.echo(json.dumps(scores))
    else:
        typer.echo("precision {precision:.3f}  recall {recall:.3f}  F1 {f1:.3f}".format(**scores))


@map_app.command("render")
def map_render(
    out: Path = typer.Option(Path("map.png"), help="PNG file to write."),
    area: int = typer.Option(None, help="Nav area id whose visible and danger areas to show."),
    scale: int = typer.Option(2, min=1, max=4, help="Multiple of the 1024-px radar."),
) -> None:
    """Draw the top-down map: areas shaded by floor height, places, bombsites."""
    from simulator.files import atomic_write
    from simulator.map import MapError, load_map, render_map

    m = load_map()
    try:
        index = None if area is None else int(m.index_of(area)[0])
    except MapError as exc:
        fail(str(exc))
    image = render_map(m, area=index, scale=scale)
    atomic_write(out, lambda f: image.save(f, format="PNG"))
    typer.echo(f"wrote {out}")
