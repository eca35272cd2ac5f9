"""`mlmove eval`: play, score and report."""

from __future__ import annotations

import json
import os
from pathlib import Path

import typer

from sandbox.eval.agents import EvalError

from .common import ADDRESS, EXECUTOR, SHARED_OUTPUT, close, executor_from, fail, read_json


def eval_command(
    scenarios: Path = typer.Option(..., help="Folder of scenario files (*.json)."),
    agents: str = typer.Option(
        "mlmove,rulemove,gamebot",
        help="Comma-separated [LABEL=]SOURCE[@CHECKPOINT][?temperature=T&hold=K]; sources "
        "mlmove, rulemove, gamebot, demonstrator (only mlmove takes sampling options: "
        "a temperature; a hold: mean decisions a player keeps its sampling quantile; "
        "an endgame_temperature: the temperature once every T is dead; a stature_hold: "
        "mean moving decisions a player keeps its stature quantile; a move_hold: mean "
        "decisions it keeps its quantile for standing or moving; a prior_scale: a multiple "
        "of a route prior's bonuses); "
        "e.g. mlmove,noattn=mlmove@runs/noattn/best.pt,mlmove?temperature=0.7,mlmove?hold=8.",
    ),
    iterations: int = typer.Option(5, min=1, help="Rounds per scenario and configuration."),
    reference: Path = typer.Option(
        None,
        help="Folder of reference traces (imported games or any rounds); default: one "
        "demonstrator round per scenario, generated into OUT/reference, and the demonstrator "
        "with other seeds is played too as the noise floor.",
    ),
    workers: int = typer.Option(
        2, min=1, help="Worker processes (one core each), or local Ray CPUs."
    ),
    executor: str = EXECUTOR,
    address: str = ADDRESS,
    shared_output: bool = SHARED_OUTPUT,
    out: Path = typer.Option(..., help="Output folder (resumed if it holds a run)."),
    max_scenarios: int = typer.Option(None, min=1, help="Only the first K scenarios."),
    seed: int = typer.Option(0, help="Seed of the whole run (rounds derive theirs from it)."),
    max_seconds: float = typer.Option(
        None, min=0.1, help="Cut every round after this many game seconds (quick runs)."
    ),
    think_every: int = typer.Option(1, help="Agents think every k ticks (1, 2, 4, 8, 16)."),
    rollout_rounds: int = typer.Option(
        100, min=0, help="Reference rounds rolled out for minJADE/minJFDE (0: none)."
    ),
    latency: Path = typer.Option(
        None, help="A `mlmove bench inference` JSON to report instead of measuring."
    ),
    progress: bool = typer.Option(True, "--progress/--no-progress"),
) -> None:
    """Play every scenario with every configuration, score them against the reference
    (SPEC §7) and write OUT/metrics.json and OUT/report.html."""
    from model.train import CheckpointError
    from sandbox.eval import runner, scores
    from sandbox.eval.agents import check_checkpoints, parse_agents, with_noise_floor
    from sandbox.eval.report import build_report
    from simulator.files import write_json
    from simulator.trace import TraceError

    try:
        configs = parse_agents(agents)
        check_checkpoints(configs)  # before any round is played
        floor = None
        if reference is None:  # the demonstrator is the reference: measure its noise floor
            configs, floor = with_noise_floor(configs)
        files = runner.scenario_files(scenarios, max_scenarios)
        run = runner.RunConfig(tuple(configs), iterations, seed, max_seconds, think_every)
        given = latency and read_json(latency, "--latency")
        runner.check_resume(run, out)
        tasks = runner.plan(run, files, out, with_reference=reference is None)
        if reference is not None:
            ref_paths = scores.reference_paths(reference)  # each one checked readable
        pool = executor_from(executor, workers, address, shared_output)
        try:
            played = runner.play(tasks, pool, progress)
            if reference is None:
                ref_paths = [t.out for t in tasks if t.iteration is None]
            runs = {
                a.label: [
                    [t.out for t in tasks if t.agent == a and t.iteration == i]
                    for i in range(iterations)
                ]
                for a in configs
            }
            summary = scores.score(
                out, configs, runs, ref_paths, pool, rollout_rounds, seed, progress=progress
            )
        finally:
            close(pool)
    except (EvalError, CheckpointError, TraceError, OSError, json.JSONDecodeError) as exc:
        fail(str(exc))
    if floor is not None:
        summary["noise_floor"] = scores.noise_floor_ratios(summary, floor.label)
    summary.update(
        scenarios=len(files),
        iterations=iterations,
        reference_source=str(reference) if reference else "demonstrator rounds (generated)",
        play=played,
        latency=given or _measure_latency(configs),
        load_average=[round(x, 2) for x in os.getloadavg()],
    )
    write_json(out / "metrics.json", summary)
    report = build_report(out)
    typer.echo(
        json.dumps({"metrics": str(out / "metrics.json"), "report": str(report), "play": played})
    )


def _measure_latency(configs) -> dict:
    """bench_inference with the first learned configuration's checkpoint."""
    from sandbox.bench.inference import bench_inference
    from sandbox.eval.agents import LEARNED
    from sandbox.eval.scores import learned_checkpoint

    learned = [c for c in configs if c.source == LEARNED]
    return bench_inference(
        queries=200, checkpoint=learned_checkpoint(learned[0]) if learned else None
    )
