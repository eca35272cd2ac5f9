"""How every `mlmove` command reports: bad input as one line on stderr with exit status 2,
results as JSON (or `key: value` lines)."""

from __future__ import annotations

import json
from pathlib import Path

import typer


def fail(message: str) -> None:
    typer.echo(f"error: {message}", err=True)
    raise typer.Exit(2)


def print_result(result: dict, as_json: bool) -> None:
    typer.echo(json.dumps(result) if as_json else "\n".join(f"{k}: {v}" for k, v in result.items()))


def read_json(path: Path, what: str):
    """A JSON file the user named; unreadable or malformed is a one-line error naming it."""
    try:
        return json.loads(Path(path).read_text())
    except (OSError, ValueError) as exc:
        fail(f"{what} {path} is not readable JSON: {exc}")


# Where the work of eval, data generate and data dagger runs (the same options on each).
EXECUTOR = typer.Option("local", help="local (this machine's processes) or ray (a Ray cluster).")
ADDRESS = typer.Option(None, help="Ray cluster address (with --executor ray; none: a local Ray).")
SHARED_OUTPUT = typer.Option(
    False, help="Ray workers write traces into OUT themselves (a path every node mounts); "
    "default: they ship them back to this machine, which writes them.",
)  # fmt: skip


def executor_from(kind: str, workers: int, address: str | None, shared: bool = False):
    """The executor of --executor/--workers/--address; a bad choice is a one-line error."""
    from sandbox.eval.executor import make_executor
    from sandbox.eval.ray_backend import ClusterError

    try:
        return make_executor(kind, workers, address, shared)
    except (ClusterError, ValueError) as exc:
        fail(str(exc))


def close(executor) -> None:
    """Stop what the executor started (a local Ray instance)."""
    getattr(executor, "close", lambda: None)()
