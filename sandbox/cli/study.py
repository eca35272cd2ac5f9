"""`mlmove study create | invite | serve | results | export`: user studies."""

from __future__ import annotations

import json
import shlex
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
    ctx: typer.Context,
    scenarios: str = typer.Option(
        ..., help="A folder of scenario files, or comma-separated bundled scenario names."
    ),
    agents: str = typer.Option(
        ..., help="Comma-separated configurations, e.g. mlmove,rulemove,gamebot,human-trace."
    ),
    out: Path = typer.Option(..., help="New study folder (must not exist or be empty)."),
    seed: int = typer.Option(0, help="Seed of every round (the same for each configuration)."),
    max_seconds: float = typer.Option(40.0, min=0.5, help="How long a round may play (s)."),
    window: str = typer.Option(
        "shortest",
        help="What every clip of a scenario shows: 'shortest' (as long as its shortest round "
        "lasts, ending 1 s before that round's end) or the first N seconds.",
    ),
    attention_checks: int = typer.Option(
        0, min=0, help="Scenarios that get a broken clip (everyone frozen) to be ranked last."
    ),
    texts: Path = typer.Option(
        None,
        help="JSON file overriding the page's texts: consent, instructions, "
        "experience_question, experience_choices.",
    ),  # fmt: skip
    experience_question: bool = typer.Option(True, help="Ask the participant's experience."),
    human_traces: Path = typer.Option(
        None,
        help="Folder of recorded rounds (*.parquet, any depth) for human-trace, matched "
        "to each scenario by its start state.",
    ),  # fmt: skip
) -> None:
    """One unlabeled clip per scenario × configuration, from the same start state and seed."""
    from sandbox.study.create import (
        create_study,
        load_texts,
        parse_agents,
        parse_window,
        resolve_scenarios,
    )

    try:
        study = create_study(
            out,
            resolve_scenarios(scenarios),
            parse_agents(agents),
            seed=seed,
            max_seconds=max_seconds,
            window=parse_window(window),
            attention_checks=attention_checks,
            texts=load_texts(texts, experience_question),
            human_traces=human_traces,
            command=command_line(ctx),
        )
    except StudyError as exc:
        fail(str(exc))
    typer.echo(
        json.dumps(
            {
                "scenarios": len(study.scenarios),
                "clips": len(study.configs),
                "windows": study.windows,
            }
        )
    )


def command_line(ctx: typer.Context) -> str:
    """The command with every option as it took effect (defaults included)."""
    words = ctx.command_path.replace(ctx.find_root().info_name, "mlmove", 1).split()
    for name, value in ctx.params.items():
        flag = "--" + name.replace("_", "-")
        if isinstance(value, bool):
            words.append(flag if value else "--no-" + flag[2:])
        elif value is not None:
            words += [flag, str(value)]
    return shlex.join(words)


@study_app.command("invite")
def invite(
    study: Path = typer.Argument(..., help="Study folder (from `study create`)."),
    count: int = typer.Option(..., min=1, max=10000, help="How many invitations to make."),
    url: str = typer.Option(
        "http://127.0.0.1:8090/", help="The address participants will reach `study serve` at."
    ),
) -> None:
    """Print one invitation link per line, each with its own unguessable token."""
    from sandbox.study.store import RESPONSES_FILE, ResponseStore, Study

    try:
        Study.load(study)
    except StudyError as exc:
        fail(str(exc))
    for token in ResponseStore(Path(study) / RESPONSES_FILE).invite(count):
        typer.echo(f"{url.rstrip('/')}/?token={token}")


@study_app.command("serve")
def serve(
    study: Path = typer.Argument(..., help="Study folder (from `study create`)."),
    host: str = typer.Option("127.0.0.1", help="Interface to bind (loopback by default)."),
    port: int = typer.Option(8090, min=1, max=65535),
) -> None:
    """Serve the study page on http://HOST:PORT/ (participants open their invitation links)."""
    from sandbox.service.server import run_service
    from sandbox.study.app import create_study_app

    try:
        app = create_study_app(study)
    except StudyError as exc:
        fail(str(exc))
    typer.echo(f"MLMove study on http://{host}:{port}/ (invitation links: `mlmove study invite`)")
    run_service(app, host, port)


@study_app.command("results")
def results(
    study: Path = typer.Argument(..., help="Study folder with responses."),
    out: Path = typer.Option(..., help="Folder for results.json and ratings.png."),
) -> None:
    """Plackett–Luce and TrueSkill ratings, Friedman and Conover tests, and a figure."""
    from sandbox.study.results import write_results

    try:
        summary = write_results(study, out)
    except StudyError as exc:
        fail(str(exc))
    worth = {c: round(r["plackett_luce_worth"], 3) for c, r in summary["configurations"].items()}
    typer.echo(json.dumps({"participants": summary["participants"], "worth": worth,
                           "warning": summary["warning"]}))  # fmt: skip


@study_app.command("export")
def export(
    study: Path = typer.Argument(..., help="Study folder with responses."),
    out: Path = typer.Option(..., help="CSV file to write."),
) -> None:
    """The raw responses, one row per participant × scenario × clip."""
    from sandbox.study.export import export_responses

    try:
        count = export_responses(study, out)
    except StudyError as exc:
        fail(str(exc))
    typer.echo(json.dumps({"rows": count, "out": str(out)}))
