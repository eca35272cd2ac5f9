"""`mlmove data ...`: demonstrations and datasets."""

from __future__ import annotations

import json
from pathlib import Path

import typer

from .common import ADDRESS, EXECUTOR, close, executor_from, fail, read_json

data_app = typer.Typer(help="Demonstrations and datasets: generate, inspect.", no_args_is_help=True)


@data_app.command("generate")
def data_generate(
    rounds: int = typer.Option(..., min=1, help="Rounds to play (ids seed-0 .. seed-N-1)."),
    out: Path = typer.Option(..., help="Dataset folder (resumed if it exists)."),
    starts: str = typer.Option(
        "retakes",
        help="Where rounds start: SOURCE[:WEIGHT],... with sources 'retakes' (random mode) or "
        "folders of scenario files, e.g. 'POOL:0.7,retakes:0.3'.",
    ),
    workers: int = typer.Option(1, min=1, help="Processes (or local Ray CPUs)."),
    seed: int = typer.Option(0, help="Run seed: round ids, starts, styles, split."),
    executor: str = EXECUTOR,
    address: str = ADDRESS,
) -> None:
    """Self-play of the scripted demonstrator, curated into a dataset; resumable."""
    from model.data.store import DatasetError
    from sandbox.data.generate import StartError, StartMix, generate

    try:
        mix = StartMix.parse(starts)
        runner = executor_from(executor, workers, address)
        try:
            counts = generate(out, rounds, starts=mix, seed=seed, executor=runner)
        finally:
            close(runner)
    except (DatasetError, StartError) as exc:
        fail(str(exc))
    typer.echo(json.dumps(counts))


@data_app.command("dagger")
def data_dagger(
    checkpoint: Path = typer.Option(..., help="The model that drives (e.g. RUN/best.pt)."),
    rounds: int = typer.Option(..., min=1, help="Rounds to play (ids seed-0 .. seed-N-1)."),
    out: Path = typer.Option(..., help="Dataset folder (resumed if it exists)."),
    starts: str = typer.Option("retakes", help="As for `data generate`: SOURCE[:WEIGHT],..."),
    expert_share: float = typer.Option(
        0.0, min=0.0, max=1.0, help="Chance per decision that the demonstrator moves instead."
    ),
    workers: int = typer.Option(1, min=1, help="Processes (or local Ray CPUs)."),
    seed: int = typer.Option(0, help="Run seed: round ids, starts, styles, split."),
    executor: str = EXECUTOR,
    address: str = ADDRESS,
) -> None:
    """DAgger rounds: the model plays both teams while a shadow demonstrator labels every
    decision; curated into a dataset to train on beside the behaviour-cloning one."""
    import functools

    from model.data.store import DatasetError
    from model.train import CheckpointError, load_model
    from sandbox.data.dagger import labelled_round
    from sandbox.data.generate import StartError, StartMix, generate

    try:
        load_model(checkpoint)  # refuse a bad checkpoint before any round is played
        play = functools.partial(
            labelled_round, checkpoint=checkpoint.resolve(), expert_share=expert_share
        )
        mix = StartMix.parse(starts)
        runner = executor_from(executor, workers, address)
        try:
            counts = generate(
                out,
                rounds,
                starts=mix,
                seed=seed,
                play=play,
                source=f"DAgger: {checkpoint.name} drives, shadow demonstrator labels",
                executor=runner,
            )
        finally:
            close(runner)
    except (DatasetError, StartError, CheckpointError) as exc:
        fail(str(exc))
    typer.echo(json.dumps(counts))


@data_app.command("stats")
def data_stats(
    dataset: Path = typer.Argument(..., help="Dataset folder."),
    out: Path = typer.Option(..., help="Folder for the PNGs and summary.json."),
) -> None:
    """Densities of start and all positions, alive counts at start, round lengths and the
    movement-class histogram as PNGs, plus a JSON summary."""
    from model.data.store import DatasetError
    from sandbox.data.stats import write_stats

    try:
        summary = write_stats(dataset, out)
    except DatasetError as exc:
        fail(str(exc))
    summary.pop("classes")
    typer.echo(json.dumps(summary))


@data_app.command("import-awpy")
def data_import_awpy(
    path: Path = typer.Argument(..., help="awpy 1.x / ESTA match JSON (rounds → frames)."),
    out: Path = typer.Option(..., help="Folder for the traces (one Parquet file per round)."),
) -> None:
    """Import the post-plant de_dust2 rounds of a JSON frame dump as traces (16 Hz)."""
    from model.data.importers import InputFormatError, awpy_to_traces

    try:
        doc = json.loads(path.read_text())
        traces = awpy_to_traces(doc, source=f"awpy json {path.name}")
    except (OSError, json.JSONDecodeError, InputFormatError) as exc:
        fail(f"{path}: {exc}")
    _save_rounds(traces, out, path.stem)


@data_app.command("import-demo")
def data_import_demo(
    path: Path = typer.Argument(..., help="CS2 demo (.dem)."),
    out: Path = typer.Option(..., help="Folder for the traces (one Parquet file per round)."),
) -> None:
    """Import the post-plant de_dust2 rounds of a CS2 demo (via demoparser2) as traces."""
    from model.data.importers import InputFormatError, demo_to_traces, read_demo

    try:
        traces = demo_to_traces(*read_demo(path), source=f"cs2 demo {path.name}")
    except InputFormatError as exc:
        fail(str(exc))
    _save_rounds(traces, out, path.stem)


def _save_rounds(traces, out: Path, stem: str) -> None:
    for trace in traces:
        trace.save(out / f"{stem}-r{trace.meta['round']}.parquet")
    typer.echo(json.dumps({"rounds": len(traces), "out": str(out)}))


@data_app.command("curate")
def data_curate(
    traces: Path = typer.Argument(..., help="Folder of traces (*.parquet)."),
    out: Path = typer.Option(..., help="Dataset folder (resumed if it exists)."),
    labels: Path = typer.Option(
        None,
        help="JSON {trace name: 1 push / 0 save} for some "
        "imported rounds; the rest get their DTWADE nearest's.",
    ),
    seed: int = typer.Option(0, help="Split seed."),
) -> None:
    """Curate traces (ours or imported) into a dataset with push/save strategy labels."""
    from model.data.build import build_dataset
    from model.data.curate import CurationError
    from simulator.map import load_map
    from simulator.trace import TraceError

    try:
        given = read_json(labels, "--labels") if labels else {}
        counts = build_dataset(traces, out, load_map(), given, split_seed=seed)
    except (OSError, ValueError, TraceError, CurationError) as exc:
        fail(str(exc))
    typer.echo(json.dumps(counts))
