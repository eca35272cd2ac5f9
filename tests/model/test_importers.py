"""The CSKNOW plant-state importer: real pro start states become scenario files."""

import json

import h5py
import numpy as np
import pytest
from typer.testing import CliRunner

from model.data.importers import InputFormatError, plant_states_to_scenarios, read_plant_states
from sandbox.cli import app
from simulator.scenario import parse_scenario
from simulator.sim import Simulator


def test_all_1430_real_starts_become_playable_scenarios(dust2, csknow, tmp_path):
    result = CliRunner().invoke(
        app,
        [
            "scenarios",
            "import-csknow",
            str(csknow / "push_only_test_plant_states.hdf5"),
            "--out",
            str(tmp_path),
        ],
    )
    assert result.exit_code == 0, result.output
    counts = json.loads(result.output)
    files = sorted(tmp_path.glob("*.json"))
    assert counts["scenarios"] == len(files) == 1430
    assert 0 < counts["snapped"] < counts["players"]  # off-mesh positions were snapped, counted
    sim = Simulator(dust2)
    players = 0
    for path in files[::37]:
        scenario = parse_scenario(path)
        players += len(scenario.players)
        obs = sim.reset(scenario)  # every position is on the mesh
        teams = [p.team for p in scenario.players]
        assert 1 <= teams.count("CT") <= 4 and 1 <= teams.count("T") <= 3
        assert obs.bombsite in "AB"
    assert players > 0


def test_sites_come_from_the_bomb_position(dust2, csknow):
    data = read_plant_states(csknow / "push_only_test_plant_states.hdf5")
    scenarios, _ = plant_states_to_scenarios({k: v[:50] for k, v in data.items()}, dust2)
    for s in scenarios:
        bomb = np.array(s.bomb_position)
        near = {site: np.linalg.norm(dust2.plant_position(site)[:2] - bomb[:2]) for site in "AB"}
        assert s.bombsite == min(near, key=near.get)


def test_wrong_files_are_named(tmp_path, dust2):
    path = tmp_path / "x.hdf5"
    path.write_bytes(b"not hdf5")
    with pytest.raises(InputFormatError, match="not a readable HDF5 file"):
        read_plant_states(path)
    with h5py.File(path, "w") as f:
        f.create_dataset("other", data=[1])
    with pytest.raises(InputFormatError, match="no 'data' group"):
        read_plant_states(path)
    with pytest.raises(InputFormatError, match="column 'c4 pos x' missing"):
        plant_states_to_scenarios({"alive CT 0": np.ones(1, bool)}, dust2)
