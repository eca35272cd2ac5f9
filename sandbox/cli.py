"""The `mlmove` command line."""

from __future__ import annotations

import json
from pathlib import Path

import typer

from sandbox.cli_errors import fail

app = typer.Typer(
    help="MLMove sandbox: human-like Counter-Strike retakes agents on de_dust2.",
    no_args_is_help=True,
)
map_app = typer.Typer(
    help="The de_dust2 world model: build its asset, render it, check it.", no_args_is_help=True
)
bench_app = typer.Typer(help="Benchmarks that print JSON.", no_args_is_help=True)
app.add_typer(map_app, name="map")
app.add_typer(bench_app, name="bench")
data_app = typer.Typer(help="Demonstrations and datasets: generate, inspect.", no_args_is_help=True)
app.add_typer(data_app, name="data")
scenario_app = typer.Typer(
    help="Round start states (JSON): list and validate.", no_args_is_help=True
)
app.add_typer(scenario_app, name="scenarios")


@app.command()
def serve(
    host: str = typer.Option("127.0.0.1", help="Interface to bind (loopback by default)."),
    port: int = typer.Option(8080, min=1, max=65535),
    clips: Path = typer.Option(Path("clips"), help="Folder for recorded clips."),
    max_sessions: int = typer.Option(4, min=1, max=32),
) -> None:
    """Start the sandbox on http://HOST:PORT: the page, the API (/docs) and the viewers."""
    import uvicorn

    from sandbox.service.app import ServiceConfig, create_app

    app_ = create_app(ServiceConfig(clips_dir=clips, max_sessions=max_sessions))
    typer.echo(f"MLMove sandbox on http://{host}:{port}/  (API docs: http://{host}:{port}/docs)")
    uvicorn.run(app_, host=host, port=port, log_level="warning", ws="websockets-sansio")


@map_app.command("summary")
def map_summary() -> None:
    """Print counts of areas, connections and places, and the bombsite plant spots."""
    from simulator.map import SITES, load_map

    m = load_map()
    info = {
        "areas": m.n_areas,
        "connections": int(len(m.nav.connections)),
        "places": list(m.places),
        "plant_positions": {s: m.plant_position(s).round(1).tolist() for s in SITES},
        "source": "awpy 1.3.1 (MIT)",
    }
    typer.echo(json.dumps(info, indent=2))


@map_app.command("build")
def map_build(
    sdist: Path = typer.Option(None, help="awpy-1.3.1.tar.gz to read (default: download it)"),
    check: bool = typer.Option(False, "--check", help="Verify the committed asset instead."),
) -> None:
    """Derive the map asset from the awpy 1.3.1 sdist on PyPI and write it into the package."""
    from simulator.map import MapError
    from simulator.map._build import ASSET_DIR, build_asset_files, check_asset, download_sdist
    from simulator.map._cache import cache_dir

    try:
        files = build_asset_files(sdist or download_sdist(cache_dir() / "awpy"))
    except MapError as exc:
        fail(str(exc))
    if check:
        differ = check_asset(files, ASSET_DIR)
        if differ:
            fail(f"committed asset differs from a fresh build: {', '.join(differ)}")
        typer.echo(f"asset in {ASSET_DIR} matches a fresh build ({len(files)} files)")
        return
    from simulator.map._build import write_asset

    write_asset(files, ASSET_DIR)
    typer.echo(f"wrote {', '.join(files)} to {ASSET_DIR}")


@map_app.command("check-visibility")
def map_check_visibility(
    reference: Path = typer.Option(..., help="engine-traced area visibility (.area.vis.gz)"),
    as_json: bool = typer.Option(False, "--json", help="Print JSON only."),
) -> None:
    """Compare the project's area PVS with an engine-traced one: precision, recall, F1."""
    from simulator.map import MapError, load_map
    from simulator.map._reference import compare_pvs, read_area_vis

    m = load_map()
    try:
        scores = compare_pvs(m.pvs, read_area_vis(reference, m.n_areas))
    except MapError as exc:
        fail(str(exc))
    if as_json:
        typer.echo(json.dumps(scores))
    else:
        typer.echo("precision {precision:.3f}  recall {recall:.3f}  F1 {f1:.3f}".format(**scores))


@map_app.command("render")
def map_render(
    out: Path = typer.Option(Path("map.png"), help="PNG file to write."),
    area: int = typer.Option(None, help="Nav area id whose visible and danger areas to show."),
    scale: int = typer.Option(2, min=1, max=4, help="Multiple of the 1024-px radar."),
) -> None:
    """Draw the top-down map: areas shaded by floor height, places, bombsites."""
    from simulator.files import atomic_write
    from simulator.map import MapError, load_map
    from simulator.map._render import render_map

    m = load_map()
    try:
        index = None if area is None else int(m.index_of(area)[0])
    except MapError as exc:
        fail(str(exc))
    image = render_map(m, area=index, scale=scale)
    atomic_write(out, lambda f: image.save(f, format="PNG"))
    typer.echo(f"wrote {out}")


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


@app.command("train")
def train_cmd(
    datasets: list[Path] = typer.Argument(
        ..., help="Dataset folder(s); several are trained on together (DAgger aggregation)."
    ),
    out: Path = typer.Option(..., help="Run folder (resumed from last.pt if present)."),
    init: Path = typer.Option(
        None, help="Start from this checkpoint's weights and architecture (fine-tuning)."
    ),
    recipe: str = typer.Option(
        "cpu",
        help="Defaults for every option below: 'cpu' (1 layer, feed-forward 256, cosine "
        "from 1e-3 after 500 warm-up steps, 6 epochs: ~2 h on 2 cores) or 'spec' (SPEC §5: "
        "4 layers, feed-forward 2048, constant 4e-5, 20 epochs).",
    ),
    layers: int = typer.Option(None, min=1),
    heads: int = typer.Option(None, min=1),
    width: int = typer.Option(None, min=8),
    feed_forward: int = typer.Option(None, min=8),
    no_attention: bool = typer.Option(False, "--no-attention", help="NOATTN ablation."),
    history: bool = typer.Option(
        False, "--history", help="HISTORY ablation: the state 125 ms earlier as extra input."
    ),
    epochs: int = typer.Option(None, min=1),
    batch_size: int = typer.Option(None, min=1),
    learning_rate: float = typer.Option(None, help="Peak rate (the constant one for 'constant')."),
    schedule: str = typer.Option(None, help="constant or cosine (warm-up, then decay)."),
    warmup_steps: int = typer.Option(None, min=0),
    seed: int = typer.Option(0),
    max_batches: int = typer.Option(None, help="Per epoch, for quick runs."),
) -> None:
    """Behaviour cloning of the movement model: metrics.csv, loss.png, best.pt (lowest test
    loss) and last.pt in the run folder."""
    import dataclasses

    from model.data.store import DatasetError
    from model.train import RECIPES, CheckpointError, train

    if recipe not in RECIPES:
        fail(f"unknown recipe {recipe!r}; recipes: {', '.join(RECIPES)}")
    base_model, base_train = RECIPES[recipe]

    def given(**values):
        return {k: v for k, v in values.items() if v is not None}

    try:
        model = dataclasses.replace(
            base_model,
            no_attention=no_attention,
            history=history,
            **given(layers=layers, heads=heads, width=width, feed_forward=feed_forward),
        )
        config = dataclasses.replace(
            base_train,
            seed=seed,
            max_batches=max_batches,
            **given(
                epochs=epochs,
                batch_size=batch_size,
                learning_rate=learning_rate,
                schedule=schedule,
                warmup_steps=warmup_steps,
            ),
        )
        rows = train(datasets, out, model, config, init=init)
    except (ValueError, DatasetError, CheckpointError) as exc:
        fail(str(exc))
    typer.echo(json.dumps(rows[-1]))


from sandbox.study.cli import study_app  # noqa: E402 - sub-apps after the main app

app.add_typer(study_app, name="study")
from sandbox.eval.cli import eval_command  # noqa: E402

app.command("eval")(eval_command)
model_app = typer.Typer(help="The learned movement model's checkpoints.", no_args_is_help=True)
app.add_typer(model_app, name="model")


@model_app.command("package")
def model_package(
    checkpoint: Path = typer.Argument(..., help="A run's best.pt or last.pt."),
    out: Path = typer.Option(..., help="Where to write the shippable checkpoint."),
) -> None:
    """Strip the optimizer state from a checkpoint (the form bundled with the project)."""
    from model.train import CheckpointError, package_checkpoint

    try:
        row = package_checkpoint(checkpoint, out)
    except CheckpointError as exc:
        fail(str(exc))
    typer.echo(json.dumps({"out": str(out), "bytes": out.stat().st_size, **row}))


@model_app.command("evaluate")
def model_evaluate(
    checkpoint: Path = typer.Argument(..., help="A checkpoint (e.g. RUN/best.pt)."),
    datasets: list[Path] = typer.Argument(..., help="Dataset folder(s) to score it on."),
    split: str = typer.Option("test", help="test, train or all."),
    batch_size: int = typer.Option(1024, min=1),
) -> None:
    """Open-loop scores of a checkpoint on datasets: masked cross-entropy ("test_loss" on
    whichever split), top-1 / top-5 per horizon, and the stand-still share of the labels."""
    from model.data.store import DatasetError
    from model.train import CheckpointError, evaluate, load_model

    splits = {"test": ("test",), "train": ("train",), "all": ("train", "test")}
    if split not in splits:
        fail(f"--split {split!r}; allowed: {', '.join(splits)}")
    try:
        scores = evaluate(load_model(checkpoint), datasets, batch_size, splits=splits[split])
    except (DatasetError, CheckpointError) as exc:
        fail(str(exc))
    typer.echo(json.dumps({"checkpoint": str(checkpoint), "split": split, **scores}))


@app.command("scenario-test")
def scenario_test(
    names: list[str] = typer.Argument(None, help="Tests to run (default: all)."),
    seeds: int = typer.Option(3, min=1, help="Runs of each case, seeds 0..N-1."),
    folder: Path = typer.Option(None, help="Folder of test files (default scenarios/tests)."),
    movement: str = typer.Option(
        None, help="Run the tests' RuleMove players with this movement source (e.g. mlmove)."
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
    from simulator.map import load_map

    tests = available_tests(folder or TEST_DIR)
    if not tests:
        fail(f"no scenario tests (*.json) in {folder or TEST_DIR}")
    unknown = [n for n in names or [] if n not in tests]
    if unknown:
        fail(f"unknown scenario test(s) {unknown}; available: {', '.join(tests)}")
    chosen = {n: tests[n] for n in names} if names else tests
    try:
        results = run_tests(chosen, load_map(), seeds, movement)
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


@bench_app.command("map")
def bench_map_cmd(
    as_json: bool = typer.Option(True, "--json/--no-json", help="Print JSON (default)."),
) -> None:
    """Point -> area (10 points) in µs and line of sight (45 pairs) in ms, one thread."""
    from sandbox.bench import bench_map

    _print(bench_map(), as_json)


def _print(result: dict, as_json: bool) -> None:
    typer.echo(json.dumps(result) if as_json else "\n".join(f"{k}: {v}" for k, v in result.items()))


@bench_app.command("sim")
def bench_sim_cmd(
    as_json: bool = typer.Option(True, "--json/--no-json", help="Print JSON (default)."),
) -> None:
    """Real-time factor of one 10-player round, and player-ticks/s over 64 games, one thread."""
    from sandbox.bench import bench_sim

    _print(bench_sim(), as_json)


@bench_app.command("agents")
def bench_agents_cmd(
    source: str = typer.Option("rulemove", help="Movement source for every player."),
    rounds: int = typer.Option(3, min=1, help="Timed rounds (after one warm-up round)."),
    as_json: bool = typer.Option(True, "--json/--no-json", help="Print JSON (default)."),
) -> None:
    """Agent stack cost (everything but the learned model) per tick for 10 players."""
    from sandbox.agents import SOURCES
    from sandbox.bench import bench_agents

    if source not in SOURCES:
        fail(f"unknown movement source {source!r}; available: {', '.join(sorted(SOURCES))}")
    _print(bench_agents(rounds=rounds, source=source), as_json)


@bench_app.command("data")
def bench_data_cmd(
    rounds: int = typer.Option(12, min=1, help="Timed 5 v 5 rounds."),
    as_json: bool = typer.Option(True, "--json/--no-json", help="Print JSON (default)."),
) -> None:
    """Demonstrator self-play + curation throughput: game-seconds per wall-second per core."""
    from sandbox.bench import bench_data

    _print(bench_data(rounds=rounds), as_json)


@bench_app.command("traces")
def bench_traces_cmd(
    rounds: int = typer.Option(2, min=1, help="Seeded 5 v 5 rounds per movement source."),
    max_seconds: float = typer.Option(15.0, min=1.0, help="Game seconds per round at most."),
    as_json: bool = typer.Option(True, "--json/--no-json", help="Print JSON (default)."),
) -> None:
    """Behaviour fingerprint: hashes of full seeded traces and their curated samples per
    movement source (equal before and after a refactor means unchanged behaviour)."""
    from sandbox.bench import bench_traces

    _print(bench_traces(rounds=rounds, max_seconds=max_seconds), as_json)


@bench_app.command("serve")
def bench_serve_cmd(
    seconds: float = typer.Option(60.0, min=1.0, help="Measured window."),
    as_json: bool = typer.Option(True, "--json/--no-json", help="Print JSON (default)."),
) -> None:
    """The service with one 5 v 5 MLMove session and a connected viewer: worst tick lag, CPU
    fraction of one core, and key press → applied latency on loopback."""
    from sandbox.service.bench import bench_serve

    _print(bench_serve(seconds=seconds), as_json)


@bench_app.command("inference")
def bench_inference_cmd(
    queries: int = typer.Option(1000, min=100, help="Timed queries per configuration."),
    checkpoint: Path = typer.Option(
        None, help="Also time this checkpoint's configuration (default: the bundled model)."
    ),
    as_json: bool = typer.Option(True, "--json/--no-json", help="Print JSON (default)."),
) -> None:
    """Single-thread model latency (median, IQR, percentiles) and its ratio to the compute
    bound from this machine's measured matrix-multiply rate."""
    from sandbox.agents.learned import DEFAULT_CHECKPOINT
    from sandbox.bench import bench_inference

    if checkpoint is None and DEFAULT_CHECKPOINT.exists():
        checkpoint = DEFAULT_CHECKPOINT
    _print(bench_inference(queries=queries, checkpoint=checkpoint), as_json)


@data_app.command("generate")
def data_generate(
    rounds: int = typer.Option(..., min=1, help="Rounds to play (ids seed-0 .. seed-N-1)."),
    out: Path = typer.Option(..., help="Dataset folder (resumed if it exists)."),
    starts: str = typer.Option(
        "retakes",
        help="Where rounds start: SOURCE[:WEIGHT],... with sources 'retakes' (random mode) or "
        "folders of scenario files, e.g. 'POOL:0.7,retakes:0.3'.",
    ),
    workers: int = typer.Option(1, min=1, help="Processes."),
    seed: int = typer.Option(0, help="Run seed: round ids, starts, styles, split."),
) -> None:
    """Self-play of the scripted demonstrator, curated into a dataset; resumable."""
    from model.data.store import DatasetError
    from sandbox.data.generate import StartError, StartMix, generate

    try:
        counts = generate(out, rounds, starts=StartMix.parse(starts), workers=workers, seed=seed)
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
    workers: int = typer.Option(1, min=1, help="Processes."),
    seed: int = typer.Option(0, help="Run seed: round ids, starts, styles, split."),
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
        counts = generate(
            out,
            rounds,
            starts=StartMix.parse(starts),
            workers=workers,
            seed=seed,
            play=play,
            source=f"DAgger: {checkpoint.name} drives, shadow demonstrator labels",
        )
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
        given = json.loads(labels.read_text()) if labels else {}
        counts = build_dataset(traces, out, load_map(), given, split_seed=seed)
    except (OSError, ValueError, TraceError, CurationError) as exc:
        fail(str(exc))
    typer.echo(json.dumps(counts))


if __name__ == "__main__":
    app()
