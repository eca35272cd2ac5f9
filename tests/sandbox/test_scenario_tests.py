"""The behaviour tests of scenarios/tests/ (dissertation §8.3) and their runner."""

import json

import pytest
from typer.testing import CliRunner

from sandbox.agents.learned import DEFAULT_CHECKPOINT
from sandbox.agents.scenario_tests import ScenarioTestError, available_tests, load_cases, run_tests
from sandbox.cli import app

runner = CliRunner()
QUICK = [n for n in available_tests() if n != "reach_bombsites"]


@pytest.mark.parametrize("name", QUICK)
def test_behaviour(dust2, name):
    ((outcome, required),) = run_tests({name: available_tests()[name]}, dust2, seeds=3)
    assert outcome.rate >= required, outcome.failures


@pytest.mark.slow
def test_every_source_reaches_every_bombsite_from_every_spawn(dust2):
    path = available_tests()["reach_bombsites"]
    cases, required = load_cases(path, dust2)
    assert len(cases) == 3 * (10 + 11)  # sources × (A spawns + B spawns)
    ((outcome, required),) = run_tests({"reach_bombsites": path}, dust2, seeds=1)
    assert outcome.rate >= required, outcome.failures


def _write(folder, name, spec):
    folder.mkdir(exist_ok=True)
    (folder / f"{name}.json").write_text(json.dumps(spec))


def test_cli_exits_nonzero_when_a_test_falls_below_its_pass_rate(tmp_path):
    scenario = json.loads((available_tests()["kill_still_enemy"]).read_text())
    scenario["time_limit"] = 0.05  # nobody kills anyone in 6 ticks
    _write(tmp_path, "too_fast", scenario)
    result = runner.invoke(app, ["scenarios", "test", "--folder", str(tmp_path), "--seeds", "1"])
    assert result.exit_code == 1
    assert "FAIL too_fast: 0/1" in result.output and "not met within 0.05 s" in result.output
    scenario["time_limit"] = 4.0
    _write(tmp_path, "too_fast", scenario)
    result = runner.invoke(
        app, ["scenarios", "test", "--folder", str(tmp_path), "--seeds", "1", "--json"]
    )
    assert result.exit_code == 0 and json.loads(result.output)[0]["ok"]


def test_malformed_tests_and_unknown_names_are_clear_errors(dust2, tmp_path):
    _write(
        tmp_path, "bad", {"scenario": {}, "time_limit": 1, "succeed_when": [{"kind": "teleported"}]}
    )
    with pytest.raises(ScenarioTestError, match="unknown condition kind 'teleported'"):
        load_cases(tmp_path / "bad.json", dust2)
    result = runner.invoke(app, ["scenarios", "test", "--folder", str(tmp_path)])
    assert result.exit_code == 2 and "unknown condition kind" in result.output
    result = runner.invoke(app, ["scenarios", "test", "nope"])
    assert result.exit_code == 2 and "unknown scenario test(s) ['nope']" in result.output


def test_tests_run_with_another_movement_source(dust2):
    path = {"push_bait_spacing": available_tests()["push_bait_spacing"]}
    ((outcome, _),) = run_tests(path, dust2, seeds=1, movement="mlmove")
    assert outcome.runs == 1
    result = runner.invoke(app, ["scenarios", "test", "push_bait_spacing", "--source", "smart"])
    assert result.exit_code == 2 and "unknown agent source 'smart'" in result.output


def test_tests_run_with_a_candidate_checkpoint(dust2, tmp_path):
    """--source mlmove@CKPT plays that checkpoint, not the bundled one: a damaged file is
    refused by name before any case runs, and a real one runs the cases."""
    test = ["scenarios", "test", "push_bait_spacing", "--seeds", "1", "--json"]
    damaged = tmp_path / "damaged.pt"
    damaged.write_bytes(b"not a checkpoint")
    result = runner.invoke(app, [*test, "--source", f"mlmove@{damaged}"])
    assert result.exit_code == 2 and str(damaged) in result.output
    result = runner.invoke(app, [*test, "--source", f"mlmove@{tmp_path / 'missing.pt'}"])
    assert result.exit_code == 2 and "is not a file" in result.output
    result = runner.invoke(app, [*test, "--source", "gamebot@x.pt"])
    assert result.exit_code == 2 and "only mlmove takes a checkpoint" in result.output
    path = {"push_bait_spacing": available_tests()["push_bait_spacing"]}
    with pytest.raises(ValueError, match="damaged.pt"):
        run_tests(path, dust2, 1, "mlmove", {"mlmove": {"checkpoint": damaged}})
    result = runner.invoke(app, [*test, "--source", f"mlmove@{DEFAULT_CHECKPOINT}?hold=2"])
    assert json.loads(result.output)[0]["runs"] == 1, result.output
