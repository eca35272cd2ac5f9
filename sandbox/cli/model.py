"""`mlmove model ...`: train, package and score the learned movement model."""

from __future__ import annotations

import json
from pathlib import Path

import typer

from model.config import RECIPES, TrainConfig, describe

from .common import fail

model_app = typer.Typer(
    help="The learned movement model: train, package, score.", no_args_is_help=True
)


@model_app.command("train")
def train_cmd(
    datasets: list[Path] = typer.Argument(
        ..., help="Dataset folder(s); several are trained on together (DAgger aggregation)."
    ),
    out: Path = typer.Option(..., help="Run folder (resumed from last.pt if present)."),
    init: Path = typer.Option(
        None,
        help="Start from this checkpoint's weights and architecture (fine-tuning); with "
        "--feed-forward, its feed-forward widened to that many units.",
    ),
    recipe: str = typer.Option(
        "cpu",
        help="Defaults for every option below: "
        + "; ".join(f"'{name}' ({describe(name)})" for name in RECIPES)
        + ". 'cpu' takes ~2 h on 2 cores; 'spec' is SPEC §5's.",
    ),
    layers: int = typer.Option(None, min=1),
    heads: int = typer.Option(None, min=1),
    width: int = typer.Option(None, min=8),
    feed_forward: int = typer.Option(None, min=8),
    no_attention: bool = typer.Option(False, "--no-attention", help="NOATTN ablation."),
    history: bool = typer.Option(
        False, "--history", help="HISTORY ablation: the state 125 ms earlier as extra input."
    ),
    motion: bool = typer.Option(
        False,
        "--motion",
        help="Also each player's displacement over those 125 ms (implies --history); such "
        "models act on the t + 125 ms horizon. With --init, added to a HISTORY checkpoint "
        "at zero weight.",
    ),
    stood: bool = typer.Option(
        False,
        "--stood",
        help="Also how long each player has stood still, up to 5 s (implies --history). With "
        "--init, added to a checkpoint at zero weight.",
    ),
    state_flags: bool = typer.Option(
        False,
        "--state-flags",
        help="Also whether each player walks, is crouched and defuses now (implies --history; "
        "needs datasets that record them, made since). With --init, added at zero weight.",
    ),
    lead: bool = typer.Option(
        False,
        "--lead",
        help="Also how far each player's nearest teammate ahead leads it on the bomb and what "
        "that teammate closed on it over the 125 ms (implies --history; model.bait). With "
        "--init, added to a checkpoint at zero weight.",
    ),
    route: bool = typer.Option(
        False,
        "--route",
        help="Also the direction in which each player's shortest walk to the bomb heads next "
        "(implies --history; model.route). With --init, it takes over the weights of the "
        "straight-line bomb direction, which restart at zero.",
    ),
    route_prior: bool = typer.Option(
        False,
        "--route-prior",
        help="Also logit bonuses read straight off the route's direction, tuned to the 16 "
        "movement directions, by side and phase (implies --route; model.net.RoutePrior). With "
        "--init, added at zero weight.",
    ),
    prior_defusing: bool = typer.Option(
        False,
        "--prior-defusing",
        help="Split the route prior's CT endgame group on whether a living CT defuses now "
        "(implies --route-prior and --state-flags; group ct_defusing). With --init, both "
        "halves start as the checkpoint's endgame group.",
    ),
    epochs: int = typer.Option(None, min=1),
    batch_size: int = typer.Option(None, min=1),
    learning_rate: float = typer.Option(None, help="Peak rate (the constant one for 'constant')."),
    schedule: str = typer.Option(None, help="constant or cosine (warm-up, then decay)."),
    warmup_steps: int = typer.Option(None, min=0),
    position_noise: float = typer.Option(
        None,
        min=0.0,
        help="Std (world units) of the Gaussian noise added to training positions (SPEC §5: "
        "20); a player's sample and its history move together.",
    ),
    noise_scope: str = typer.Option(
        None,
        help="What the position noise moves: all (every feature read off positions) or "
        "encoding (only the position encoding; the bomb's direction and distance, the lead "
        "and the route stay as played).",
    ),
    endgame_weight: float = typer.Option(
        None,
        help="Loss weight of the samples in which every T is dead, the CTs' walk to the "
        "defuse (1: the plain mean).",
    ),
    bait_weight: float = typer.Option(
        None,
        help="Loss weight of the CTs the stalled-leader bait rule makes stand (model.bait; "
        "1: the plain mean).",
    ),
    follow_weight: float = typer.Option(
        None,
        help="Loss weight of the CTs with a teammate ahead that the bait rule lets walk: "
        "the other side of its decision, so that a bait weight does not teach standing behind "
        "every teammate (1: the plain mean).",
    ),
    push_weight: float = typer.Option(
        None,
        help="Loss weight of the CTs with a teammate close behind, whose start delay and "
        "waits the demonstrator's push rule ends (model.bait; 1: the plain mean).",
    ),
    prior_rate_scale: float = typer.Option(
        None,
        help="The route prior's weights learn at this multiple of the rate (they start at "
        "zero; Adam moves a weight about the rate per step).",
    ),
    prior_only: bool = typer.Option(
        False,
        "--prior-only",
        help="Train only the route prior (with --init and --route-prior): every other weight "
        "stays as the checkpoint's, and an added route input feeds the prior alone (it does "
        "not take over the straight line).",
    ),
    prior_groups: str = typer.Option(
        None,
        help="Comma-separated groups of the route prior that learn: t (T), ct (CT while a T "
        "lives), ct_endgame (CT after the last T; with --prior-defusing while no CT "
        "defuses), ct_defusing (CT after the last T while a CT defuses); the others keep "
        "their weights (zero when the prior is added). Default: all.",
    ),
    seed: int = typer.Option(0),
    max_batches: int = typer.Option(None, help="Per epoch, for quick runs."),
    nproc: int = typer.Option(
        1,
        min=1,
        help="Data-parallel processes on this machine (DDP: gloo on CPUs, nccl on "
        "GPUs; the batch is split between them). Under torchrun leave it at 1.",
    ),  # fmt: skip
) -> None:
    """Behaviour cloning of the movement model: metrics.csv, loss.png, best.pt (lowest test
    loss) and last.pt in the run folder."""
    import dataclasses

    from model.data.store import DatasetError
    from model.train import CheckpointError, train

    if recipe not in RECIPES:
        fail(f"unknown recipe {recipe!r}; recipes: {', '.join(RECIPES)}")
    if init is not None and (layers or heads or width or no_attention or history):
        fail(
            "--init takes the checkpoint's architecture: of the model options only "
            "--feed-forward (wider), --motion, --stood, --state-flags, --lead, --route, "
            "--route-prior and --prior-defusing can change it"
        )
    base_model, base_train = RECIPES[recipe]

    def given(**values):
        return {k: v for k, v in values.items() if v is not None}

    route_prior = route_prior or prior_defusing
    state_flags = state_flags or prior_defusing
    try:
        model = dataclasses.replace(
            base_model,
            no_attention=no_attention,
            history=history or motion or stood or state_flags or lead or route or route_prior,
            motion=motion,
            stood=stood,
            state_flags=state_flags,
            lead=lead,
            route=route or route_prior,
            route_prior=route_prior,
            prior_defusing=prior_defusing,
            **given(layers=layers, heads=heads, width=width, feed_forward=feed_forward),
        )
        config = dataclasses.replace(
            base_train,
            seed=seed,
            max_batches=max_batches,
            prior_only=prior_only,
            **given(
                epochs=epochs,
                batch_size=batch_size,
                learning_rate=learning_rate,
                schedule=schedule,
                warmup_steps=warmup_steps,
                position_noise=position_noise,
                noise_scope=noise_scope,
                endgame_weight=endgame_weight,
                bait_weight=bait_weight,
                follow_weight=follow_weight,
                push_weight=push_weight,
                prior_rate_scale=prior_rate_scale,
                prior_groups=tuple(g.strip() for g in prior_groups.split(","))
                if prior_groups
                else None,
            ),
        )
        grow = feed_forward if init is not None else None
        rows = train(datasets, out, model, config, init=init, nproc=nproc, init_feed_forward=grow)
    except (ValueError, DatasetError, CheckpointError) as exc:
        fail(str(exc))
    typer.echo(json.dumps(rows[-1]))


@model_app.command("package")
def model_package(
    checkpoint: Path = typer.Argument(..., help="A run's best.pt or last.pt."),
    out: Path = typer.Option(..., help="Where to write the shippable checkpoint."),
    prior_scale: float = typer.Option(
        1.0,
        help="Multiply the route prior's weights by this: the checkpoint then plays as "
        "mlmove?prior_scale=S played the original.",
    ),
) -> None:
    """Strip the optimizer state from a checkpoint (the form bundled with the project)."""
    from model.train import CheckpointError, package_checkpoint

    try:
        row = package_checkpoint(checkpoint, out, prior_scale)
    except CheckpointError as exc:
        fail(str(exc))
    typer.echo(json.dumps({"out": str(out), "bytes": out.stat().st_size, **row}))


@model_app.command("evaluate")
def model_evaluate(
    checkpoint: Path = typer.Argument(..., help="A checkpoint (e.g. RUN/best.pt)."),
    datasets: list[Path] = typer.Argument(..., help="Dataset folder(s) to score it on."),
    split: str = typer.Option("test", help="test, train or all."),
    batch_size: int = typer.Option(TrainConfig().batch_size, min=1),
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


@model_app.command("average")
def model_average(
    checkpoints: list[Path] = typer.Argument(..., help="Checkpoints of one architecture."),
    out: Path = typer.Option(..., help="Where to write the averaged checkpoint."),
    weights: str = typer.Option(None, help="Comma-separated weight per checkpoint; default equal."),
) -> None:
    """Average the weights of checkpoints of one architecture (e.g. fine-tunes of one start
    that differ in training seed) into one checkpoint of the same size."""
    from model.average import average_checkpoints

    try:
        parsed = None if weights is None else [float(w) for w in weights.split(",")]
    except ValueError:
        fail(f"--weights {weights!r}: give numbers separated by commas, e.g. 0.7,0.3")
    try:
        record = average_checkpoints(checkpoints, out, parsed)
    except ValueError as exc:  # CheckpointError included
        fail(str(exc))
    typer.echo(json.dumps({"out": str(out), "bytes": out.stat().st_size, **record}))
