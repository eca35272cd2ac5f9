"""`mlmove study create | serve | results`: user studies."""

from __future__ import annotations

import json
from pathlib import Path

import typer

from sandbox.study.store import StudyError

from .common import fail

study_app = typer.Typer(
    help="User study: rank unlabeled clips by how human-like the movement is.",
    no_args_is_help=True,
)


@study_app.command("create")
def create(
    scenarios: str = typer.Option(
        ..., help="A folder of scenario files, or comma-separated bundled scenario names."
    ),
    agents: str = typer.Option(
        ..., help="Comma-separated configurations, e.g. mlmove,rulemove,gamebot,human-trace."
    ),
    out: Path = typer.Option(..., help="New study folder (must not exist or be empty)."),
    seed: int = typer.Option(0, help="Seed of every round (the same for each configuration)."),
    max_seconds: float = typer.Option(40.0, min=0.5, help="Clip length limit in game seconds."),
    human_traces: Path = typer.Option(
        None, help="Folder of <scenario>.parquet human traces (for human-trace)."
    ),
) -> None:
    """One unlabeled clip per scenario × configuration, from the same start state and seed."""
    from sandbox.study.create import create_study, parse_agents, resolve_scenarios

    try:
        study = create_study(
            out,
            resolve_scenarios(scenarios),
            parse_agents(agents),
            seed=seed,
            max_seconds=max_seconds,
            human_traces=human_traces,
        )
    except StudyError as exc:
        fail(str(exc))
    typer.echo(json.dumps({"scenarios": len(study.scenarios), "clips": len(study.configs)}))


@study_app.command("serve")
def serve(
    study: Path = typer.Argument(..., help="Study folder (from `study create`)."),
    host: str = typer.Option("127.0.0.1", help="Interface to bind (loopback by default)."),
    port: int = typer.Option(8090, min=1, max=65535),
) -> None:
    """Serve the study page on http://HOST:PORT/ (?participant=ID to name a participant)."""
    from sandbox.service.server import run_service
    from sandbox.study.app import create_study_app

    try:
        app = create_study_app(study)
    except StudyError as exc:
        fail(str(exc))
    typer.echo(f"MLMove study on http://{host}:{port}/")
    run_service(app, host, port)


@study_app.command("results")
def results(
    study: Path = typer.Argument(..., help="Study folder with responses."),
    out: Path = typer.Option(..., help="Folder for results.json and ratings.png."),
) -> None:
    """TrueSkill rating per configuration, Kruskal–Wallis and Dunn's tests, and a figure."""
    from sandbox.study.results import write_results

    try:
        summary = write_results(study, out)
    except StudyError as exc:
        fail(str(exc))
    ratings = {c: round(r["mu"], 2) for c, r in summary["configurations"].items()}
    typer.echo(json.dumps({"responses": summary["responses"], "mu": ratings}))
