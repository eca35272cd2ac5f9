"""`mlmove bench ...`: benchmarks that print JSON."""

from __future__ import annotations

from pathlib import Path

import typer

from .common import fail, print_result

bench_app = typer.Typer(help="Benchmarks that print JSON.", no_args_is_help=True)


@bench_app.command("map")
def bench_map_cmd(
    as_json: bool = typer.Option(True, "--json/--no-json", help="Print JSON (default)."),
) -> None:
    """Point -> area (10 points) in µs and line of sight (45 pairs) in ms, one thread."""
    from sandbox.bench.world import bench_map

    print_result(bench_map(), as_json)


@bench_app.command("sim")
def bench_sim_cmd(
    as_json: bool = typer.Option(True, "--json/--no-json", help="Print JSON (default)."),
) -> None:
    """Real-time factor of one 10-player round, and player-ticks/s over 64 games, one thread."""
    from sandbox.bench.world import bench_sim

    print_result(bench_sim(), as_json)


@bench_app.command("agents")
def bench_agents_cmd(
    source: str = typer.Option("rulemove", help="Movement source for every player."),
    rounds: int = typer.Option(3, min=1, help="Timed rounds (after one warm-up round)."),
    as_json: bool = typer.Option(True, "--json/--no-json", help="Print JSON (default)."),
) -> None:
    """Agent stack cost (everything but the learned model) per tick for 10 players."""
    from sandbox.agents import AgentError, check_source
    from sandbox.bench.agents import bench_agents

    try:
        check_source(source)
    except AgentError as exc:
        fail(str(exc))
    print_result(bench_agents(rounds=rounds, source=source), as_json)


@bench_app.command("data")
def bench_data_cmd(
    rounds: int = typer.Option(12, min=1, help="Timed 5 v 5 rounds."),
    as_json: bool = typer.Option(True, "--json/--no-json", help="Print JSON (default)."),
) -> None:
    """Demonstrator self-play + curation throughput: game-seconds per wall-second per core."""
    from sandbox.bench.agents import bench_data

    print_result(bench_data(rounds=rounds), as_json)


@bench_app.command("traces")
def bench_traces_cmd(
    rounds: int = typer.Option(2, min=1, help="Seeded 5 v 5 rounds per movement source."),
    max_seconds: float = typer.Option(15.0, min=1.0, help="Game seconds per round at most."),
    as_json: bool = typer.Option(True, "--json/--no-json", help="Print JSON (default)."),
) -> None:
    """Behaviour fingerprint: hashes of full seeded traces and their curated samples per
    movement source (equal before and after a refactor means unchanged behaviour)."""
    from sandbox.bench.agents import bench_traces

    print_result(bench_traces(rounds=rounds, max_seconds=max_seconds), as_json)


@bench_app.command("serve")
def bench_serve_cmd(
    seconds: float = typer.Option(60.0, min=1.0, help="Measured window."),
    as_json: bool = typer.Option(True, "--json/--no-json", help="Print JSON (default)."),
) -> None:
    """The service with one 5 v 5 MLMove session and a connected viewer: worst tick lag, CPU
    fraction of one core, and key press → applied latency on loopback."""
    from sandbox.bench.serve import bench_serve

    print_result(bench_serve(seconds=seconds), as_json)


@bench_app.command("soak")
def bench_soak_cmd(
    minutes: float = typer.Option(2.0, min=0.1, help="How long to run after the warm-up."),
    speed: float = typer.Option(1.0, min=0.25, max=8.0, help="The session's game speed."),
    as_json: bool = typer.Option(True, "--json/--no-json", help="Print JSON (default)."),
) -> None:
    """The service under viewers joining and leaving, humans taking a player and letting go,
    and edits, for MINUTES: resident memory growth, worst tick lag, errors."""
    from sandbox.bench.soak import bench_soak

    print_result(bench_soak(minutes=minutes, speed=speed), as_json)


@bench_app.command("cluster")
def bench_cluster_cmd(
    rounds: int = typer.Option(24, min=8, help="Evaluation rounds per executor."),
    workers: int = typer.Option(2, min=1, help="Processes of the pool and CPUs of local Ray."),
    as_json: bool = typer.Option(True, "--json/--no-json", help="Print JSON (default)."),
) -> None:
    """Rounds/s of the same rounds on the process pool and on local Ray, Ray's per-task cost,
    and the projected rounds/s on N nodes (needs the cluster extra)."""
    from sandbox.bench.cluster import bench_cluster
    from sandbox.eval.ray_backend import ClusterError

    try:
        print_result(bench_cluster(rounds, workers), as_json)
    except ClusterError as exc:
        fail(str(exc))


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
    from model.train import CheckpointError, load_model
    from sandbox.agents.learned import DEFAULT_CHECKPOINT
    from sandbox.bench.inference import bench_inference

    if checkpoint is None and DEFAULT_CHECKPOINT.exists():
        checkpoint = DEFAULT_CHECKPOINT
    try:
        if checkpoint is not None:
            load_model(checkpoint)  # refuse a bad file before timing anything
    except CheckpointError as exc:
        fail(str(exc))
    print_result(bench_inference(queries=queries, checkpoint=checkpoint), as_json)


@bench_app.command("page")
def bench_page_cmd(
    timeout: float = typer.Option(120.0, min=10, help="Seconds to wait for the 3-D view."),
    as_json: bool = typer.Option(True, "--json/--no-json", help="Print JSON (default)."),
) -> None:
    """Seconds from opening the page in headless Chromium until the map, the players and the
    3-D view are drawn (needs chromium)."""
    from sandbox.bench.browser import CHROMIUM
    from sandbox.bench.page import bench_page

    if CHROMIUM is None:
        fail("chromium is not installed (apt-get install -y chromium)")
    print_result(bench_page(timeout), as_json)
