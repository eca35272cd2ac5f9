"""Shared fixtures: the loaded map and the read-only reference data in ../shared."""

from pathlib import Path

import pytest

from simulator.map import load_map

REPO = Path(__file__).resolve().parents[1]
CSKNOW = REPO.parent / "shared" / "data" / "csknow"


@pytest.fixture(scope="session", autouse=True)
def _data_folder(tmp_path_factory):
    """Programs write users' files (clips, saved scenarios) into the data folder: a temporary
    one for the tests, never the tester's own."""
    with pytest.MonkeyPatch.context() as patch:
        patch.setenv("MLMOVE_DATA", str(tmp_path_factory.mktemp("mlmove-data")))
        yield


@pytest.fixture(scope="session")
def dust2():
    return load_map()


@pytest.fixture(scope="session")
def csknow() -> Path:
    if not (CSKNOW / "de_dust2.nav").is_file():
        pytest.skip(f"reference data not found at {CSKNOW} (the read-only ../shared checkout)")
    return CSKNOW
