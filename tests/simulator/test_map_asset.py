"""The committed asset: agreement with the game's nav file, loading errors, the build script."""

import io
import json
import shutil
import tarfile

import numpy as np
import pytest
from typer.testing import CliRunner

from sandbox.cli import app
from simulator.map import MapError, load_nav
from simulator.map._build import (
    ASSET_DIR,
    ASSET_FILES,
    build_asset_files,
    check_asset,
    download_sdist,
    write_asset,
)
from simulator.map._cache import cache_dir
from tests.simulator.navfile import read_nav

SPEC_PLACES = {
    "BombsiteA",
    "BombsiteB",
    "Catwalk",
    "TopofMid",
    "ExtendedA",
    "TRamp",
    "TunnelStairs",
    "TSpawn",
    "OutsideTunnel",
    "UnderA",
    "Short",
    "UpperTunnel",
    "CTSpawn",
    "LongA",
    "LongDoors",
    "OutsideLong",
    "LowerTunnel",
    "Hole",
    "ShortStairs",
    "Side",
    "MidDoors",
    "BDoors",
    "Ramp",
    "ARamp",
    "Pit",
    "Middle",
}


def test_asset_matches_the_games_nav_file(dust2, csknow):
    places, areas = read_nav((csknow / "de_dust2.nav").read_bytes())
    assert set(places) == SPEC_PLACES == set(dust2.places)
    assert [a.id for a in areas] == dust2.ids.tolist()
    nav = dust2.nav
    np.testing.assert_allclose([a.nw[:2] for a in areas], nav.box_min, atol=1e-3)
    np.testing.assert_allclose([a.se[:2] for a in areas], nav.box_max, atol=1e-3)
    np.testing.assert_allclose([(a.nw[2], a.se[2]) for a in areas], nav.corner_z, atol=1e-3)
    assert [a.place for a in areas] == dust2.place_of(np.arange(dust2.n_areas))
    # every awpy connection is a neighbour link of the nav file
    links = {(a.id, b) for a in areas for b in a.neighbours}
    assert {(int(dust2.ids[a]), int(dust2.ids[b])) for a, b in nav.connections} <= links


def test_asset_counts(dust2):
    assert dust2.n_areas == 1118
    assert len(dust2.nav.connections) == 4214
    assert len(dust2.places) == 26
    assert (ASSET_DIR / "LICENSE-awpy.txt").read_text().startswith("MIT License")


def test_missing_asset_file_is_named(tmp_path):
    for name in ASSET_FILES[1:]:
        shutil.copy(ASSET_DIR / name, tmp_path / name)
    with pytest.raises(MapError, match="de_dust2.json is missing"):
        load_nav(tmp_path)


def test_corrupt_or_foreign_asset_is_rejected(tmp_path):
    for name in ASSET_FILES:
        shutil.copy(ASSET_DIR / name, tmp_path / name)
    (tmp_path / "de_dust2.json").write_text("{not json")
    with pytest.raises(MapError, match="not a valid map asset"):
        load_nav(tmp_path)
    raw = json.loads((ASSET_DIR / "de_dust2.json").read_text())
    (tmp_path / "de_dust2.json").write_text(json.dumps({**raw, "schema": 99}))
    with pytest.raises(MapError, match="schema 99"):
        load_nav(tmp_path)


def _fake_sdist(path, connections="1,2\n2,1\n"):
    """A tarball laid out like awpy's sdist, holding a two-area map."""
    root = "awpy-1.3.1/"
    members = {
        "awpy/data/nav/nav_info.csv": "mapName,areaId,areaName,northWestX,northWestY,northWestZ,"
        "southEastX,southEastY,southEastZ\nde_dust2,2,LongA,50,0,0,100,50,0\n"
        "de_dust2,1,,0,0,0,50,50,8\nde_bank,3,Roof,0,0,0,1,1,1\n",
        "awpy/data/nav/de_dust2.txt": connections,
        "awpy/data/map/map_data.json": json.dumps(
            {"de_dust2": {"pos_x": -1, "pos_y": 2, "scale": 4.4}}
        ),
        "awpy/data/map/de_dust2.png": "png bytes",
        "LICENSE": "MIT License\n",
    }
    with tarfile.open(path, "w:gz") as tar:
        for name, text in members.items():
            data = text.encode()
            info = tarfile.TarInfo(root + name)
            info.size = len(data)
            tar.addfile(info, io.BytesIO(data))
    return path


def test_build_from_sdist_is_deterministic_and_checkable(tmp_path):
    sdist = _fake_sdist(tmp_path / "awpy.tar.gz")
    files = build_asset_files(sdist)
    assert files == build_asset_files(sdist)
    asset = json.loads(files["de_dust2.json"])
    assert asset["areas"]["id"] == [1, 2]  # sorted by id, other maps dropped
    assert asset["places"] == ["LongA"] and asset["areas"]["place"] == [-1, 0]
    out = tmp_path / "asset"
    write_asset(files, out)
    assert check_asset(files, out) == []
    nav = load_nav(out)
    assert nav.ids.tolist() == [1, 2] and nav.connections.tolist() == [[0, 1], [1, 0]]
    (out / "de_dust2.json").write_text("changed")
    assert check_asset(files, out) == ["de_dust2.json"]


def test_build_rejects_connections_to_unknown_areas(tmp_path):
    sdist = _fake_sdist(tmp_path / "awpy.tar.gz", connections="1,7\n")
    with pytest.raises(MapError, match="1->7"):
        build_asset_files(sdist)


@pytest.mark.slow
def test_committed_asset_equals_a_fresh_build_from_pypi():
    """Downloads awpy 1.3.1 from PyPI once (cached) and compares byte for byte."""
    sdist = download_sdist(cache_dir() / "awpy")
    result = CliRunner().invoke(app, ["map", "build", "--check", "--sdist", str(sdist)])
    assert result.exit_code == 0, result.output
    assert "matches a fresh build" in result.output
