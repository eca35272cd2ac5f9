"""The `mlmove` command line: one module per command group."""

from __future__ import annotations

import typer

from .bench import bench_app
from .data import data_app
from .eval import eval_command
from .maps import map_app
from .model import model_app
from .scenarios import scenario_app
from .serve import serve
from .study import study_app

app = typer.Typer(
    help="MLMove sandbox: human-like Counter-Strike retakes agents on de_dust2.",
    no_args_is_help=True,
)
app.command("serve")(serve)
app.command("eval")(eval_command)
for name, group in (
    ("map", map_app),
    ("scenarios", scenario_app),
    ("data", data_app),
    ("model", model_app),
    ("study", study_app),
    ("bench", bench_app),
):
    app.add_typer(group, name=name)

__all__ = ["app"]
