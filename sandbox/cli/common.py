"""How every `mlmove` command reports: bad input as one line on stderr with exit status 2,
results as JSON (or `key: value` lines)."""

from __future__ import annotations

import json

import typer


def fail(message: str) -> None:
    typer.echo(f"error: {message}", err=True)
    raise typer.Exit(2)


def print_result(result: dict, as_json: bool) -> None:
    typer.echo(json.dumps(result) if as_json else "\n".join(f"{k}: {v}" for k, v in result.items()))
