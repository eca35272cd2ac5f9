"""How every `mlmove` subcommand reports bad input: one line on stderr, exit status 2."""

from __future__ import annotations

import typer


def fail(message: str) -> None:
    typer.echo(f"error: {message}", err=True)
    raise typer.Exit(2)
