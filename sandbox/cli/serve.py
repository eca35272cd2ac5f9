"""`mlmove serve`: the sandbox service."""

from __future__ import annotations

from pathlib import Path

import typer


def serve(
    host: str = typer.Option("127.0.0.1", help="Interface to bind (loopback by default)."),
    port: int = typer.Option(8080, min=1, max=65535),
    data_dir: Path = typer.Option(
        None,
        help="Folder for everything the sandbox writes: clips/ and scenarios/ in it (default: "
        "the data folder, $MLMOVE_DATA or ~/.local/share/mlmove).",
    ),
    clips: Path = typer.Option(
        None, help="Folder for recorded clips (default: clips/ in the data folder)."
    ),
    scenarios: Path = typer.Option(
        None, help="Folder for saved scenarios (default: scenarios/ in the data folder)."
    ),
    max_sessions: int = typer.Option(4, min=1, max=32),
    allow_host: list[str] = typer.Option(
        [],
        help="Also answer requests for this host name (repeatable; '*' for any). Only "
        "127.0.0.1 and localhost are answered by default.",
    ),
) -> None:
    """Start the sandbox on http://HOST:PORT: the page, the API (/docs) and the viewers."""
    from sandbox.service.app import ServiceConfig, create_app
    from sandbox.service.config import LOOPBACK_HOSTS
    from sandbox.service.server import run_service

    if data_dir is not None:
        clips, scenarios = clips or data_dir / "clips", scenarios or data_dir / "scenarios"
    folders = {"clips_dir": clips, "scenarios_dir": scenarios}
    config = ServiceConfig(
        max_sessions=max_sessions,
        allowed_hosts=(*LOOPBACK_HOSTS, *allow_host),
        **{k: v for k, v in folders.items() if v is not None},
    )
    app_ = create_app(config)
    typer.echo(f"MLMove sandbox on http://{host}:{port}/  (API docs: http://{host}:{port}/docs)")
    typer.echo("It answers once the simulator is compiled: ~30 s on a first start, seconds after.")
    run_service(app_, host, port)
