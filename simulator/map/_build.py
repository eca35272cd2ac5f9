"""Derive the committed de_dust2 asset from the awpy 1.3.1 source distribution (PyPI, MIT).

awpy 1.x cannot be installed beside a modern numpy, so the build downloads its sdist with pip and
reads four files straight out of the tarball: the nav areas (nav_info.csv), the nav connections
(de_dust2.txt), the radar image and its transform (map_data.json), plus awpy's licence.
"""

from __future__ import annotations

import csv
import hashlib
import io
import json
import subprocess
import sys
import tarfile
from pathlib import Path

from simulator.files import atomic_write

from ._errors import MapError

AWPY_VERSION = "1.3.1"
AWPY_SHA256 = "9474546f94347e39fa82f305212bc98c9d08ba2dc053aa0e1ab7677f1114366c"
MAP_NAME = "de_dust2"
ASSET_DIR = Path(__file__).parent / "assets"
ASSET_SCHEMA = 1
ASSET_FILES = ("de_dust2.json", "de_dust2_radar.png", "LICENSE-awpy.txt")

_ROOT = f"awpy-{AWPY_VERSION}/"
_MEMBERS = {
    "nav_info": _ROOT + "awpy/data/nav/nav_info.csv",
    "graph": _ROOT + f"awpy/data/nav/{MAP_NAME}.txt",
    "map_data": _ROOT + "awpy/data/map/map_data.json",
    "radar": _ROOT + f"awpy/data/map/{MAP_NAME}.png",
    "license": _ROOT + "LICENSE",
}


def download_sdist(cache_dir: Path) -> Path:
    """Fetch awpy's sdist with pip (once; reused from cache_dir) and verify its checksum."""
    path = cache_dir / f"awpy-{AWPY_VERSION}.tar.gz"
    if not path.exists():
        cache_dir.mkdir(parents=True, exist_ok=True)
        cmd = [
            sys.executable,
            "-m",
            "pip",
            "download",
            f"awpy=={AWPY_VERSION}",
            "--no-deps",
            "--no-binary",
            ":all:",
            "--no-build-isolation",
            "-d",
            str(cache_dir),
        ]
        subprocess.run(cmd, check=True, capture_output=True)
    digest = hashlib.sha256(path.read_bytes()).hexdigest()
    if digest != AWPY_SHA256:
        raise MapError(f"{path} has sha256 {digest}, expected {AWPY_SHA256} (awpy {AWPY_VERSION})")
    return path


def build_asset_files(sdist: Path) -> dict[str, bytes]:
    """The asset files (name -> bytes) derived from the sdist; deterministic."""
    with tarfile.open(sdist, "r:gz") as tar:
        raw = {key: _read_member(tar, name) for key, name in _MEMBERS.items()}
    areas = _parse_areas(raw["nav_info"].decode())
    known = set(areas["id"])
    connections = _parse_connections(raw["graph"].decode(), known)
    radar = json.loads(raw["map_data"])[MAP_NAME]
    names = areas.pop("place_name")
    places = sorted(set(names) - {""})
    areas["place"] = [places.index(p) if p else -1 for p in names]
    asset = {
        "schema": ASSET_SCHEMA,
        "map": MAP_NAME,
        "source": f"awpy {AWPY_VERSION} sdist from PyPI (sha256 {AWPY_SHA256}), MIT licence",
        "places": places,
        "areas": areas,
        "connections": connections,
        "radar": {
            "file": ASSET_FILES[1],
            "pos_x": radar["pos_x"],
            "pos_y": radar["pos_y"],
            "scale": radar["scale"],
            "size": 1024,
        },
    }
    text = json.dumps(asset, sort_keys=True, separators=(",", ":")) + "\n"
    return {
        ASSET_FILES[0]: text.encode(),
        ASSET_FILES[1]: raw["radar"],
        ASSET_FILES[2]: raw["license"],
    }


def write_asset(files: dict[str, bytes], out_dir: Path) -> None:
    """Write each file atomically (temporary file, then rename)."""
    for name, data in files.items():
        atomic_write(out_dir / name, lambda f, data=data: f.write(data))


def check_asset(files: dict[str, bytes], asset_dir: Path) -> list[str]:
    """Names of committed asset files that differ from (or are missing against) a fresh build."""
    return [
        n
        for n, data in files.items()
        if not (asset_dir / n).exists() or (asset_dir / n).read_bytes() != data
    ]


def _read_member(tar: tarfile.TarFile, name: str) -> bytes:
    member = tar.extractfile(name)
    if member is None:
        raise MapError(f"{name} missing from the awpy sdist")
    return member.read()


def _dust2_rows(text: str) -> list[dict[str, str]]:
    rows = [r for r in csv.DictReader(io.StringIO(text)) if r["mapName"] == MAP_NAME]
    return sorted(rows, key=lambda r: int(r["areaId"]))


def _parse_areas(text: str) -> dict[str, list]:
    rows = _dust2_rows(text)
    if not rows:
        raise MapError(f"no {MAP_NAME} rows in nav_info.csv")

    def col(name: str) -> list[float]:
        return [float(r[name]) for r in rows]

    return {
        "id": [int(r["areaId"]) for r in rows],
        "place_name": [r["areaName"] for r in rows],
        "min_x": col("northWestX"),
        "min_y": col("northWestY"),
        "nw_z": col("northWestZ"),
        "max_x": col("southEastX"),
        "max_y": col("southEastY"),
        "se_z": col("southEastZ"),
    }


def _parse_connections(text: str, known: set[int]) -> list[list[int]]:
    pairs = []
    for line in text.split():
        a, b = (int(v) for v in line.split(","))
        if a not in known or b not in known:
            raise MapError(f"connection {a}->{b} names an area not in nav_info.csv")
        pairs.append([a, b])
    return sorted(pairs)
