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
