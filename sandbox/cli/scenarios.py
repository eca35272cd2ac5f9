"""`mlmove scenarios ...`: round start states and the agent behaviour tests."""

from __future__ import annotations

import json
from pathlib import Path

import typer

from .common import fail

scenario_app = typer.Typer(
    help="Round start states (JSON): list, validate, import; the agent behaviour tests.",
    no_args_is_help=True,
)


@scenario_app.command("list")
def scenario_list() -> None:
    """The example scenarios shipped with the project."""
    from simulator.scenario import bundled_scenarios

    for name, path in bundled_scenarios().items():
        typer.echo(f"{name}\t{path}")


@scenario_app.command("check")
def scenario_check(path: Path = typer.Argument(..., help="Scenario JSON file.")) -> None:
    """Validate a scenario file (schema, team sizes, positions on the nav mesh)."""
    from simulator.map import load_map
    from simulator.scenario import ScenarioError, check_on_mesh, parse_scenario

    try:
        scenario = parse_scenario(path)
        check_on_mesh(load_map(), scenario)
    except ScenarioError as exc:
        fail(str(exc))
    teams = [p.team for p in scenario.players]
    typer.echo(
        f"ok: site {scenario.bombsite}, {teams.count('CT')} CT vs {teams.count('T')} T, "
        f"{scenario.time_left:g} s left"
    )


@scenario_app.command("from-trace")
def scenario_from_trace(
    trace: Path = typer.Argument(
        ..., help="A recorded round (.parquet: a sandbox clip's, an imported demo's)."
    ),
    out: Path = typer.Option(..., help="Scenario file to write (JSON)."),
) -> None:
    """The round's start (its first tick's living players, bomb and time) as a scenario: the
    setup a study's human-trace clip of that round is matched to."""
    from sandbox.service.errors import SessionError
    from sandbox.service.state import live_scenario
    from simulator.files import write_json
    from simulator.map import load_map
    from simulator.trace import Trace, TraceError

    world = load_map()
    try:
        scenario = live_scenario(Trace.load(trace).observation(0, world), world)
    except (TraceError, SessionError) as exc:
        fail(f"{trace}: {exc}")
    write_json(out, scenario.model_dump(mode="json"))
    typer.echo(f"wrote {out}: site {scenario.bombsite}, {len(scenario.players)} players")


@scenario_app.command("test")
def scenario_test(
    names: list[str] = typer.Argument(None, help="Tests to run (default: all)."),
    seeds: int = typer.Option(3, min=1, help="Runs of each case, seeds 0..N-1."),
    folder: Path = typer.Option(None, help="Folder of test files (default scenarios/tests)."),
    source: str = typer.Option(
        None,
        help="Run the tests' RuleMove players with this movement source (e.g. mlmove), or"
        " with a candidate model: mlmove@CHECKPOINT[?temperature=T&hold=K], as in eval --agents.",
    ),
    as_json: bool = typer.Option(False, "--json", help="Print JSON."),
) -> None:
    """Run the agent behaviour tests in scenarios/tests/; exits 1 when a test's pass rate
    falls below the rate its file requires."""
    from sandbox.agents.scenario_tests import (
        TEST_DIR,
        ScenarioTestError,
        available_tests,
        run_tests,
    )
    from sandbox.eval.agents import check_checkpoints, parse_agent
    from simulator.map import load_map

    tests = available_tests(folder or TEST_DIR)
    if not tests:
        fail(f"no scenario tests (*.json) in {folder or TEST_DIR}")
    unknown = [n for n in names or [] if n not in tests]
    if unknown:
        fail(f"unknown scenario test(s) {unknown}; available: {', '.join(tests)}")
    chosen = {n: tests[n] for n in names} if names else tests
    try:
        movement, options = None, None
        if source:  # the same SOURCE[@CHECKPOINT][?OPTIONS] as eval --agents
            config = parse_agent(source)
            check_checkpoints([config])
            movement, options = config.source, config.source_options()
        results = run_tests(chosen, load_map(), seeds, movement, options)
    except (ScenarioTestError, ValueError) as exc:
        fail(str(exc))
    report = [
        {
            "test": o.name,
            "passed": o.passed,
            "runs": o.runs,
            "rate": o.rate,
            "required": req,
            "ok": o.rate >= req,
            "failures": o.failures[:5],
        }
        for o, req in results
    ]
    if as_json:
        typer.echo(json.dumps(report, indent=2))
    else:
        for r in report:
            mark = "PASS" if r["ok"] else "FAIL"
            typer.echo(
                f"{mark} {r['test']}: {r['passed']}/{r['runs']} "
                f"({r['rate']:.0%}, needs {r['required']:.0%})"
            )
            for why in r["failures"] if not r["ok"] else []:
                typer.echo(f"     {why}")
    if not all(r["ok"] for r in report):
        raise typer.Exit(1)


@scenario_app.command("import-csknow")
def scenario_import_csknow(
    paths: list[Path] = typer.Argument(..., help="CSKNOW plant-state HDF5 file(s)."),
    out: Path = typer.Option(..., help="Folder for the scenario files (one per kept row)."),
    exclude: list[Path] = typer.Option(
        [], help="Plant-state file(s) whose states are left out (e.g. the evaluation starts)."
    ),
) -> None:
    """Turn CSKNOW plant states (e.g. the 1430 real pro post-plant starts) into scenario
    files; positions off the nav mesh are snapped to the nearest valid point and counted.
    Rows without a living CT and a living T are skipped. With --exclude, rows matching a
    state of those files are dropped (a training pool that holds no evaluation start)."""
    import numpy as np

    from model.data.csknow import (
        InputFormatError,
        matches,
        plant_states_to_scenarios,
        read_plant_states,
        write_scenarios,
    )
    from simulator.map import load_map

    world, report = load_map(), {"out": str(out), "files": {}}
    try:
        excluded = [read_plant_states(p) for p in exclude]
        for path in paths:
            states = read_plant_states(path)
            playable = states.playable()
            keep = playable.copy()
            for other in excluded:
                keep &= ~matches(states, other)
            scenarios, counts = plant_states_to_scenarios(states, world, np.flatnonzero(keep))
            write_scenarios(scenarios, out, path.stem)
            report["files"][path.stem] = {
                **counts,
                "unplayable": int((~playable).sum()),
                "excluded": int((playable & ~keep).sum()),
            }
    except InputFormatError as exc:
        fail(str(exc))
    per_file = report["files"].values()
    for key in ("scenarios", "players", "snapped", "unplayable", "excluded"):
        report[key] = sum(c[key] for c in per_file)
    report["max_snap_distance"] = max(c["max_snap_distance"] for c in per_file)
    typer.echo(json.dumps(report))
