"""The CSKNOW plant-state importer: real pro start states become scenario files, with health
read as the file's fractions, and training pools that hold no evaluation start."""

import json

import h5py
import numpy as np
import pytest
from typer.testing import CliRunner

from model.data.csknow import (
    InputFormatError,
    PlantStates,
    health_points,
    matches,
    plant_states_to_scenarios,
    read_plant_states,
)
from sandbox.cli import app
from simulator.scenario import parse_scenario
from simulator.sim import Simulator

EVAL = "push_only_test_plant_states.hdf5"


def _import(args, out):
    result = CliRunner().invoke(app, ["scenarios", "import-csknow", *args, "--out", str(out)])
    assert result.exit_code == 0, result.output
    return json.loads(result.output)


def test_all_1430_real_starts_become_playable_scenarios(dust2, csknow, tmp_path):
    counts = _import([str(csknow / EVAL)], tmp_path)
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


def test_health_and_armor_are_read_as_fractions_of_the_real_file(dust2, csknow):
    states = read_plant_states(csknow / EVAL)
    scenarios, _ = plant_states_to_scenarios(states, dust2)
    health = np.array([p.health for s in scenarios for p in s.players])
    armor = np.array([p.armor for s in scenarios for p in s.players])
    alive = states.alive()
    raw = np.column_stack([states.column("health", t, i) for t in ("CT", "T") for i in range(5)])[
        alive
    ]
    assert len(health) == len(raw) == 6385
    assert np.median(health) == 100 and health.min() >= 1
    # the imported distribution is the file's, scaled: every decile within a point
    for q in (10, 25, 50, 75, 90):
        assert abs(np.percentile(health, q) - 100 * np.percentile(raw, q)) <= 1.0
    assert np.mean(health <= 29) == pytest.approx(np.mean(raw <= 0.29), abs=0.01)
    assert np.median(armor) >= 90 and armor.max() == 100
    assert health_points(np.array([0.004, 0.5, 1.0]), np.array([True, True, False])).tolist() == [
        1,
        50,
        0,
    ]


def test_files_without_health_start_players_at_full_health(dust2, csknow):
    states = read_plant_states(csknow / "plantStates.hdf5")  # the "ct 0 pos x" column style
    rows = np.flatnonzero(states.playable())[:20]
    scenarios, counts = plant_states_to_scenarios(states, dust2, rows)
    assert counts["scenarios"] == 20
    assert {(p.health, p.armor, p.helmet) for s in scenarios for p in s.players} == {
        (100, 100, True)
    }


def test_the_training_pool_holds_no_evaluation_start(dust2, csknow, tmp_path):
    counts = _import(
        [
            str(csknow / "test_plant_states.hdf5"),
            str(csknow / "plantStates.hdf5"),
            "--exclude",
            str(csknow / EVAL),
        ],
        tmp_path / "pool",
    )
    per_file = counts["files"]
    # most evaluation starts reappear in test_plant_states a few ticks apart
    assert 800 <= per_file["test_plant_states"]["excluded"] <= 1430
    assert counts["scenarios"] == len(list((tmp_path / "pool").glob("*.json"))) > 2000
    # the pool's scenario files, read back, against the 1430 as imported (both snapped)
    evaluation, _ = plant_states_to_scenarios(read_plant_states(csknow / EVAL), dust2)
    pool = [parse_scenario(p) for p in sorted((tmp_path / "pool").glob("*.json"))]
    assert not matches(_as_plant_states(pool), _as_plant_states(evaluation)).any()
    # and the check is not vacuous: evaluation starts in any slot order do match
    shuffled = [s.model_copy(update={"players": s.players[::-1]}) for s in evaluation[:40]]
    assert matches(_as_plant_states(shuffled), _as_plant_states(evaluation)).all()


def _as_plant_states(scenarios):
    """Scenarios written back into a test-style column table."""
    n = len(scenarios)
    bombs = np.array([s.bomb_position for s in scenarios])
    data = {f"c4 pos {c}": bombs[:, k] for k, c in enumerate("xyz")}
    for team in ("CT", "T"):
        for i in range(5):
            data[f"alive {team} {i}"] = np.zeros(n, bool)
            for c in "xyz":
                data[f"player pos {team} {i} {c}"] = np.zeros(n)
    for r, s in enumerate(scenarios):
        slot = {"CT": 0, "T": 0}
        for p in s.players:
            i = slot[p.team]
            slot[p.team] += 1
            data[f"alive {p.team} {i}"][r] = True
            for k, c in enumerate("xyz"):
                data[f"player pos {p.team} {i} {c}"][r] = p.position[k]
    return PlantStates(data)


def test_sites_come_from_the_bomb_position(dust2, csknow):
    states = read_plant_states(csknow / EVAL)
    scenarios, _ = plant_states_to_scenarios(states, dust2, np.arange(50))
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
        PlantStates({"alive CT 0": np.ones(1, bool)})
