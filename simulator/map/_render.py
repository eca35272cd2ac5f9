"""Top-down picture of the map: areas shaded by floor height over the radar image."""

from __future__ import annotations

import numpy as np
from PIL import Image, ImageDraw, ImageFont

from ._map import SITES, Map

_LOW, _HIGH = np.array([40, 70, 160]), np.array([250, 210, 80])  # floor colour ramp
_VISIBLE, _DANGER, _SOURCE = (60, 200, 90), (230, 50, 50), (255, 255, 255)


def render_map(m: Map, area: int | None = None, scale: int = 2) -> Image.Image:
    """The map at `scale` × radar resolution; with `area`, its visible areas (green), danger
    areas (red, outlined) and the area itself (white)."""
    size = m.nav.radar_size * scale
    radar = Image.open(m.nav.radar_file).convert("RGB").resize((size, size))
    img = Image.blend(radar, Image.new("RGB", radar.size), 0.55)
    draw = ImageDraw.Draw(img)
    z = m.centres[:, 2]
    shade = (z - z.min()) / max(np.ptp(z), 1e-6)
    colour = (_LOW + (_HIGH - _LOW) * shade[:, None]).astype(int)
    lo = m.to_radar(m.nav.box_min) * scale
    hi = m.to_radar(m.nav.box_max) * scale
    fill = [tuple(c) for c in colour]
    if area is not None:
        for a in m.visible_areas(area):
            fill[a] = _VISIBLE
        fill[area] = _SOURCE
    for a in np.argsort(z):  # upper floors drawn last, over what lies beneath them
        draw.rectangle(_rect(lo[a], hi[a]), fill=fill[a], outline=(20, 20, 20))
    if area is not None:
        for a in m.danger_areas(area):
            draw.rectangle(_rect(lo[a], hi[a]), outline=_DANGER, width=max(2, scale))
    _label_places(m, draw, scale)
    _mark_sites(m, draw, scale)
    return img


def _rect(p: np.ndarray, q: np.ndarray) -> list[float]:
    return [min(p[0], q[0]), min(p[1], q[1]), max(p[0], q[0]), max(p[1], q[1])]


def _label_places(m: Map, draw: ImageDraw.ImageDraw, scale: int) -> None:
    font = ImageFont.load_default(size=9 * scale)
    for place in m.places:
        areas = m.areas_of_place(place)
        at = m.to_radar(m.centres[areas, :2].mean(axis=0)) * scale
        draw.text(
            tuple(at),
            place,
            fill=(255, 255, 255),
            font=font,
            anchor="mm",
            stroke_width=max(1, scale),
            stroke_fill=(0, 0, 0),
        )


def _mark_sites(m: Map, draw: ImageDraw.ImageDraw, scale: int) -> None:
    font = ImageFont.load_default(size=14 * scale)
    for site in SITES:
        x, y = m.to_radar(m.plant_position(site)[:2]) * scale
        r = 6 * scale
        draw.line([x - r, y - r, x + r, y + r], fill=(255, 60, 60), width=2 * scale)
        draw.line([x - r, y + r, x + r, y - r], fill=(255, 60, 60), width=2 * scale)
        draw.text(
            (x, y - 3 * r),
            site,
            fill=(255, 60, 60),
            font=font,
            anchor="mm",
            stroke_width=scale,
            stroke_fill=(0, 0, 0),
        )
