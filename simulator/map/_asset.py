"""Load the committed de_dust2 asset (written by `mlmove map build`) into arrays."""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ._build import ASSET_DIR, ASSET_FILES, ASSET_SCHEMA
from ._errors import MapError


@dataclass(frozen=True)
class NavData:
    """Nav areas in ascending id order; index i everywhere means the i-th area."""

    ids: np.ndarray  # (n,) int64 nav area ids
    box_min: np.ndarray  # (n, 2) float64 x, y of the north-west (minimum) corner
    box_max: np.ndarray  # (n, 2) float64 x, y of the south-east (maximum) corner
    corner_z: np.ndarray  # (n, 2) float64 floor z at the north-west and south-east corners
    place: np.ndarray  # (n,) int64 index into places, -1 for unnamed areas
    places: tuple[str, ...]
    connections: np.ndarray  # (m, 2) int64 (from index, to index)
    radar_file: Path
    radar_origin: tuple[float, float]  # world x, y of the radar image's top-left pixel
    radar_scale: float  # world units per radar pixel
    radar_size: int
    digest: str  # sha256 of the asset JSON: keys caches of derived data


def load_nav(asset_dir: Path = ASSET_DIR) -> NavData:
    """Read and validate the asset; a missing or malformed file raises MapError naming it."""
    for name in ASSET_FILES:
        if not (asset_dir / name).is_file():
            raise MapError(f"map asset file {asset_dir / name} is missing; run `mlmove map build`")
    path = asset_dir / ASSET_FILES[0]
    text = path.read_bytes()
    try:
        raw = json.loads(text)
        schema = raw["schema"]
        nav = None if schema != ASSET_SCHEMA else _nav_from_json(raw, asset_dir, text)
    except (KeyError, TypeError, json.JSONDecodeError) as exc:
        raise MapError(f"{path} is not a valid map asset: {exc!r}") from exc
    if nav is None:
        raise MapError(f"{path} has schema {schema}; this code reads schema {ASSET_SCHEMA}")
    if np.any(np.diff(nav.ids) <= 0):
        raise MapError(f"{path}: area ids must be unique and ascending")
    return nav


def _nav_from_json(raw: dict, asset_dir: Path, text: bytes) -> NavData:
    areas, radar = raw["areas"], raw["radar"]
    ids = np.asarray(areas["id"], dtype=np.int64)
    index = {int(a): i for i, a in enumerate(ids)}
    pairs = [(index[a], index[b]) for a, b in raw["connections"]]
    return NavData(
        ids=ids,
        box_min=np.column_stack([areas["min_x"], areas["min_y"]]).astype(np.float64),
        box_max=np.column_stack([areas["max_x"], areas["max_y"]]).astype(np.float64),
        corner_z=np.column_stack([areas["nw_z"], areas["se_z"]]).astype(np.float64),
        place=np.asarray(areas["place"], dtype=np.int64),
        places=tuple(raw["places"]),
        connections=np.array(pairs, dtype=np.int64).reshape(-1, 2),
        radar_file=asset_dir / radar["file"],
        radar_origin=(float(radar["pos_x"]), float(radar["pos_y"])),
        radar_scale=float(radar["scale"]),
        radar_size=int(radar["size"]),
        digest=hashlib.sha256(text).hexdigest(),
    )
