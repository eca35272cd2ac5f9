"""The map's pictures for the view, drawn once per map: the radar image with the nav mesh's
area outlines drawn into it, and the place names on a transparent layer of the same size.
Drawn into textures rather than sent as thousands of lines and labels, the map costs the
viewer two images (software WebGL took tens of seconds for the geometry)."""

from __future__ import annotations

import functools
import io

import numpy as np
from PIL import Image, ImageDraw, ImageFont

from simulator.map import Map

from . import labels

SIZE = 1024  # pixels per side: the radar file's own (larger textures load slowly in software GL)
OUTLINE = (150, 175, 200, 70)  # RGBA: faint, so the radar reads through
NAME_HEIGHT = 80.0  # world units: the place names' text height


@functools.lru_cache(maxsize=2)
def radar_layers(world: Map) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(SIZE, SIZE, 3) radar with area outlines, (SIZE, SIZE, 4) place-name layer, and the
    name boxes in world units as (k, 4) [x0, y0, x1, y1] (player labels keep off them)."""
    nav = world.nav
    base = Image.open(nav.radar_file).convert("RGBA").resize((SIZE, SIZE), Image.LANCZOS)
    outlines = Image.new("RGBA", base.size, (0, 0, 0, 0))
    draw = ImageDraw.Draw(outlines)
    lo, hi = _pixels(world, nav.box_min), _pixels(world, nav.box_max)
    for (x0, y1), (x1, y0) in zip(lo, hi, strict=True):  # world y grows north, rows south
        draw.rectangle([x0, y0, x1, y1], outline=OUTLINE, width=1)
    radar = np.asarray(Image.alpha_composite(base, outlines).convert("RGB"))
    names, boxes = _place_names(world)
    return radar, names, boxes


def _place_names(world: Map) -> tuple[np.ndarray, np.ndarray]:
    places = [n for p, n in enumerate(world.places) if (world.nav.place == p).any()]
    at = np.array(
        [world.centres[world.nav.place == world.places.index(n), :2].mean(0) for n in places]
    )
    centres, boxes = labels.layout(at, places, NAME_HEIGHT)
    layer = Image.new("RGBA", (SIZE, SIZE), (0, 0, 0, 0))
    draw = ImageDraw.Draw(layer)
    px_per_unit = SIZE / (world.nav.radar_size * world.nav.radar_scale)
    font = ImageFont.load_default(size=max(int(NAME_HEIGHT * px_per_unit), 8))
    for name, centre, box in zip(places, centres, boxes, strict=True):
        (x0, y1), (x1, y0) = _pixels(world, box[:2]), _pixels(world, box[2:])
        draw.rounded_rectangle([x0, y0, x1, y1], radius=4, fill=(15, 18, 22, 170))
        cx, cy = _pixels(world, centre)
        draw.text((cx, cy), name, font=font, fill=(225, 230, 235, 255), anchor="mm")
    return np.asarray(layer), boxes


@functools.lru_cache(maxsize=2)
def radar_jpeg(world: Map) -> bytes:
    """The radar with its outlines and place names in one JPEG: the page shows it while the
    3-D view loads."""
    picture, names, _ = radar_layers(world)
    flat = Image.alpha_composite(Image.fromarray(picture).convert("RGBA"), Image.fromarray(names))
    out = io.BytesIO()
    flat.convert("RGB").save(out, format="JPEG", quality=85)
    return out.getvalue()


def radar_bounds(world: Map) -> list[float]:
    """The world box the radar pictures cover, [x0, y0, x1, y1] (their first row is y1)."""
    nav = world.nav
    side = nav.radar_size * nav.radar_scale
    ox, oy = nav.radar_origin
    return [float(ox), float(oy - side), float(ox + side), float(oy)]


def _pixels(world: Map, xy: np.ndarray) -> np.ndarray:
    """Pixel (column, row) of world points in the SIZE-pixel pictures."""
    return world.to_radar(xy) * (SIZE / world.nav.radar_size)
