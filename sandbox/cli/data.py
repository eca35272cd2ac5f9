"""`mlmove data ...`: demonstrations and datasets."""

from __future__ import annotations

import functools
import json
from pathlib import Path

import typer

from model.bait import PUSH_SPACING as PUSH_DEFAULT

from .common import ADDRESS, EXECUTOR, close, executor_from, fail, read_json

BAIT = typer.Option(
    False,
    "--bait",
    help="The demonstrator's CTs follow the stalled-leader bait rule (model.bait; off as "
    "bundled): a CT stands while a teammate leads it on the bomb by less than 200, or by less "
    "than 300 and stalls.",
)

PUSH_SPACING = typer.Option(
    PUSH_DEFAULT,
    "--push-spacing",
    min=0.0,
    help="The demonstrator's push rule (model.bait): a CT with a teammate less than this "
    "many units farther from the bomb behind it ends its start delay and waits and takes no "
    "flank; 0 turns it off (as every dataset made before session 44).",
)


def _rules(bait: bool, push_spacing: float) -> dict:
    """The demonstrator rules that differ from its defaults (recorded in the manifest)."""
    return {
        **({"bait": True} if bait else {}),
        **({"push_spacing": push_spacing} if push_spacing != PUSH_DEFAULT else {}),
    }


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
    bait: bool = BAIT,
    push_spacing: float = PUSH_SPACING,
    executor: str = EXECUTOR,
    address: str = ADDRESS,
) -> None:
    """Self-play of the scripted demonstrator, curated into a dataset; resumable."""
    from model.data.store import DatasetError
    from sandbox.data.generate import StartError, StartMix, demonstrations, generate

    try:
        mix = StartMix.parse(starts)
        runner = executor_from(executor, workers, address)
        try:
            play = functools.partial(demonstrations, rules=_rules(bait, push_spacing))
            counts = generate(out, rounds, starts=mix, seed=seed, play=play, executor=runner)
        finally:
            close(runner)
    except (DatasetError, StartError) as exc:
        fail(str(exc))
    typer.echo(json.dumps(counts))


CHECKPOINT = typer.Option(..., help="The model that drives (e.g. RUN/best.pt).")
ROUNDS = typer.Option(..., min=1, help="Rounds to play (ids seed-0 .. seed-N-1).")
OUT = typer.Option(..., help="Dataset folder (resumed if it exists).")
STARTS = typer.Option("retakes", help="As for `data generate`: SOURCE[:WEIGHT],...")
WORKERS = typer.Option(1, min=1, help="Processes (or local Ray CPUs).")
SEED = typer.Option(0, help="Run seed: round ids, starts, styles, split.")


@data_app.command("dagger")
def data_dagger(
    checkpoint: Path = CHECKPOINT,
    rounds: int = ROUNDS,
    out: Path = OUT,
    starts: str = STARTS,
    expert_share: float = typer.Option(
        0.0, min=0.0, max=1.0, help="Chance per decision that the demonstrator moves instead."
    ),
    workers: int = WORKERS,
    seed: int = SEED,
    bait: bool = BAIT,
    push_spacing: float = PUSH_SPACING,
    executor: str = EXECUTOR,
    address: str = ADDRESS,
) -> None:
    """DAgger rounds: the model plays both teams while a shadow demonstrator labels every
    decision; curated into a dataset to train on beside the behaviour-cloning one."""
    from sandbox.data.dagger import labelled_round

    source = f"DAgger: {checkpoint.name} drives, shadow demonstrator labels"
    rules = _rules(bait, push_spacing)
    play = functools.partial(labelled_round, expert_share=expert_share, rules=rules)
    _student_rounds(
        play, source, checkpoint, rounds, out, starts, seed, (executor, workers, address)
    )


@data_app.command("catk")
def data_catk(
    checkpoint: Path = CHECKPOINT,
    rounds: int = ROUNDS,
    out: Path = OUT,
    starts: str = STARTS,
    top_k: int = typer.Option(
        3,
        min=1,
        max=97,
        help="Each decision plays the closest to the teacher's path of the "
        "model's K most likely classes.",
    ),
    workers: int = WORKERS,
    seed: int = SEED,
    executor: str = EXECUTOR,
    address: str = ADDRESS,
) -> None:
    """CAT-K rounds: the demonstrator plays a round, then the model plays it again from the
    same start, pulled along the demonstrator's path (closest among its top-K classes) and
    labelled toward it; curated into a dataset to train on beside the behaviour-cloning one."""
    from sandbox.data.catk import labelled_round

    source = f"CAT-K: {checkpoint.name} drives along the demonstrator's path, top {top_k}"
    play = functools.partial(labelled_round, top_k=top_k)
    _student_rounds(
        play, source, checkpoint, rounds, out, starts, seed, (executor, workers, address)
    )


def _student_rounds(play, source, checkpoint, rounds, out, starts, seed, runner) -> None:
    """Rounds the model at `checkpoint` drives, labelled by `play` (DAgger, CAT-K), into the
    dataset at `out`; a bad checkpoint or --starts fails before any round is played."""
    from model.data.store import DatasetError
    from model.train import CheckpointError, load_model
    from sandbox.data.generate import StartError, StartMix, generate

    try:
        load_model(checkpoint)
        play = functools.partial(play, checkpoint=checkpoint.resolve())
        mix = StartMix.parse(starts)
        executor = executor_from(*runner)
        try:
            counts = generate(
                out, rounds, starts=mix, seed=seed, play=play, source=source, executor=executor
            )
        finally:
            close(executor)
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
