"""Behaviour cloning of the movement model (SPEC.md §5 settings by default).

A run folder holds: last.pt (resume point), best.pt (lowest test loss), metrics.csv (per epoch:
train/test loss, top-1 and top-5 accuracy per horizon), loss.png and run.json (configs).
Checkpoints load with torch.load(weights_only=True) and carry their model configuration and
feature schema; loading into a mismatched model is refused with a message saying why.
"""

from __future__ import annotations

import csv
import dataclasses
import math
import time
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import torch
from torch.nn.parallel import DistributedDataParallel
from tqdm import tqdm

from model import distributed
from model import features as F
from model.config import PRIOR_GROUPS, ModelConfig, TrainConfig
from model.data.store import check_shards, dataset_folders, iterate_batches, read_manifest
from model.movement import N_DIRECTIONS, STAND_STILL
from model.net import MovementModel, masked_cross_entropy
from simulator.files import atomic_write, write_json

CHECKPOINT_SCHEMA = 1


class CheckpointError(ValueError):
    """A checkpoint that is corrupt or does not fit the model or features in use."""


def train(
    dataset: Path | Sequence[Path],
    run: Path,
    model_config: ModelConfig | None = None,
    config: TrainConfig | None = None,
    progress: bool = True,
    init: Path | None = None,
    nproc: int = 1,
    init_feed_forward: int | None = None,
) -> list[dict]:
    """Train (or resume) a run on one dataset or several aggregated ones; returns the metrics
    rows of every epoch so far. init: start from that checkpoint's weights (fine-tuning, e.g.
    a DAgger iteration), with a fresh optimizer; the model configuration is the checkpoint's,
    its feed-forward grown to init_feed_forward units when that is given (warm_start).
    nproc > 1: data-parallel in that many local processes (model/distributed.py); under
    torchrun the processes are torchrun's."""
    config = config or TrainConfig()
    if config.prior_only and not (init and model_config and model_config.route_prior):
        raise ValueError(
            "prior_only trains a warm start's route prior: it needs init and route_prior"
        )
    datasets = dataset_folders(dataset)
    for folder in datasets:
        check_shards(folder)  # fail early on a foreign or damaged dataset
    _check_split(datasets, config, nproc)  # here, before any process starts
    args = (datasets, Path(run), model_config, config, progress, init, init_feed_forward)
    if nproc > 1:
        distributed.spawn(nproc, _train, *args)
        return read_checkpoint(Path(run) / "last.pt")["metrics"]
    return _train(*args)


def _train(datasets, run, model_config, config, progress, init, init_feed_forward) -> list[dict]:
    ranks = distributed.current()
    _check_split(datasets, config, ranks.world)  # torchrun's processes come here directly
    run.mkdir(parents=True, exist_ok=True)
    device = _device(config, ranks)
    torch.manual_seed(config.seed)  # the same initial weights on every rank
    if (run / "last.pt").exists():
        state = read_checkpoint(run / "last.pt")
        model = model_from_checkpoint(state).to(device)
        rows = state["metrics"]
    else:
        model_config = model_config or ModelConfig()
        if init:
            model = warm_start(
                init,
                motion=model_config.motion,
                feed_forward=init_feed_forward,
                stood=model_config.stood,
                lead=model_config.lead,
                route=model_config.route,
                route_prior=model_config.route_prior,
                state_flags=model_config.state_flags,
                prior_defusing=model_config.prior_defusing,
                route_takes_over=not config.prior_only,
            )
        else:
            model = MovementModel(model_config)
        model = model.to(device)
        state, rows = None, []
    _restrict_training(model, config)
    stepped = model if ranks.world == 1 else DistributedDataParallel(model)
    optim = torch.optim.Adam(
        _parameter_groups(model, config), lr=config.learning_rate, betas=(0.9, 0.999), eps=1e-8
    )
    if state is not None:
        optim.load_state_dict(state["optimizer"])
    if ranks.main:
        write_json(
            run / "run.json",
            {
                "model": model.config.to_dict(),
                "train": dataclasses.asdict(config),
                "datasets": [str(d) for d in datasets],
                "init": str(init) if init else None,
                "processes": ranks.world,
            },
        )
    amp = _autocast_dtype(device) if config.mixed_precision else None
    scaler = torch.amp.GradScaler("cuda", enabled=amp == torch.float16)
    best = min((r["test_loss"] for r in rows), default=float("inf"))
    for epoch in range(len(rows), config.epochs):
        t0 = time.perf_counter()
        train_loss = _train_epoch(
            stepped, optim, scaler, datasets, config, epoch, device, amp, progress, ranks
        )
        if ranks.main:
            test = evaluate(model, datasets, config.batch_size, device, config.max_batches)
            row = {
                "epoch": epoch + 1,
                "train_loss": train_loss,
                **test,
                "seconds": time.perf_counter() - t0,
            }
            first = optim.param_groups[0]  # the schedule's rate at the epoch's last step
            row["learning_rate"] = first["lr"] / first.get("scale", 1.0)
            rows.append(row)
            if test["test_loss"] < best:
                best = test["test_loss"]
                save_checkpoint(run / "best.pt", model, optim, rows)
            save_checkpoint(run / "last.pt", model, optim, rows)
            _write_metrics(run, rows)
        distributed.barrier(ranks)
    if not ranks.main and len(rows) < config.epochs:  # rank 0 wrote the epochs' rows
        rows = read_checkpoint(run / "last.pt")["metrics"]
    return rows


def _check_split(datasets: Sequence[Path], config: TrainConfig, processes: int) -> None:
    """Data-parallel training needs a batch that splits evenly and a shard per process."""
    if config.batch_size % processes:
        raise ValueError(
            f"batch size {config.batch_size} does not split over {processes} processes"
        )
    shards = sum(len(read_manifest(f)["shards"]) for f in datasets)
    if shards < processes:
        raise ValueError(f"the data has {shards} shard(s); {processes} processes need one each")


def _device(config: TrainConfig, ranks: distributed.Ranks) -> torch.device:
    """The configured device; `auto`: a GPU where there is one (one per local rank)."""
    if config.device != "auto":
        return torch.device(config.device)
    if torch.cuda.is_available():
        return torch.device("cuda", ranks.rank % torch.cuda.device_count())
    return torch.device("cpu")


def _batches(dataset, split, config, seed, noise, device, model_config, ranks=None):
    ranks = ranks or distributed.Ranks()
    for b in iterate_batches(
        dataset,
        split,
        config.batch_size // ranks.world,
        seed=seed,
        position_noise=noise,
        noise_scope=config.noise_scope,
        history=model_config.history,
        motion=model_config.motion,
        stood=model_config.stood,
        lead=model_config.lead,
        route=model_config.route,
        state_flags=model_config.state_flags,
        share=ranks.share,
    ):
        yield (
            torch.from_numpy(b["tokens"]).to(device),
            torch.from_numpy(b["alive"]).to(device),
            torch.from_numpy(b["labels"]).to(device),
            {name: torch.from_numpy(b[key]).to(device) for name, key in RULE.items()},
        )


def batches_per_epoch(
    datasets: Sequence[Path], config: TrainConfig, ranks: distributed.Ranks | None = None
) -> int:
    """Training steps in one epoch: the batches of this rank's shards (the loader batches
    each shard on its own), and in data-parallel runs the fewest any rank has, so that every
    rank takes the same steps."""
    ranks = ranks or distributed.Ranks()
    sizes = []
    for folder in datasets:
        manifest = read_manifest(folder)
        in_train: dict[str, int] = {}
        for r in manifest["rounds"]:
            if r["split"] == "train":
                in_train[r["shard"]] = in_train.get(r["shard"], 0) + r["samples"]
        sizes += [in_train.get(s["file"], 0) for s in manifest["shards"]]
    batch = config.batch_size // ranks.world
    n = min(
        sum(math.ceil(v / batch) for v in sizes[rank :: ranks.world]) for rank in range(ranks.world)
    )
    return n if config.max_batches is None else min(n, config.max_batches)


def _autocast_dtype(device: torch.device):
    """fp16 on CUDA; bf16 on CPUs with native bf16 matrix units (AMX / AVX512-BF16: ~2.3×
    faster training here); None (fp32) elsewhere."""
    if device.type == "cuda":
        return torch.float16
    try:
        native = torch.ops.mkldnn._is_mkldnn_bf16_supported()
    except (AttributeError, RuntimeError):
        native = False
    return torch.bfloat16 if device.type == "cpu" and native else None


def _restrict_training(model: MovementModel, config: TrainConfig) -> None:
    """What learns: with prior_only the route prior alone (every other weight frozen), and
    of the prior only config.prior_groups (all of them by default)."""
    if config.prior_only:
        for name, p in model.named_parameters():
            p.requires_grad_(name.startswith("route_prior."))
    if set(config.prior_groups) == set(PRIOR_GROUPS):
        return
    if model.route_prior is None:
        raise ValueError("prior_groups chooses groups of the route prior: the model has none")
    missing = set(config.prior_groups) - set(model.route_prior.groups)
    if missing:
        raise ValueError(
            f"prior_groups {','.join(sorted(missing))}: the model's route prior has only "
            f"{', '.join(model.route_prior.groups)} (ct_defusing needs prior_defusing)"
        )
    if set(model.route_prior.groups) <= set(config.prior_groups):
        return
    model.route_prior.learn_only(config.prior_groups)


def _parameter_groups(model: MovementModel, config: TrainConfig) -> list[dict]:
    """The optimizer's groups of the weights that learn, each with the scale of the
    schedule's rate it learns at: the route prior's zero-initialised weights at
    prior_rate_scale (Adam moves a weight by at most about the rate per step, too little for
    a prior of a few nats in a short fine-tune)."""
    split = {False: [], True: []}
    for name, p in model.named_parameters():
        if p.requires_grad:
            split[name.startswith("route_prior.")].append(p)
    scales = {False: 1.0, True: config.prior_rate_scale}
    return [{"params": split[k], "scale": scales[k]} for k in (False, True) if split[k]]


def _train_epoch(model, optim, scaler, dataset, config, epoch, device, amp, progress, ranks):
    model.train()
    total, count = 0.0, 0
    seed = config.seed * 1000 + epoch
    per_epoch = batches_per_epoch(dataset, config, ranks)
    noise = config.position_noise
    batches = _batches(dataset, "train", config, seed, noise, device, _config(model), ranks)
    bar = tqdm(
        batches, desc=f"epoch {epoch + 1}", disable=not (progress and ranks.main), unit="batch"
    )
    for k, (tokens, alive, labels, rules) in enumerate(bar):
        if k >= per_epoch:
            break
        rate = config.rate(epoch * per_epoch + k, config.epochs * per_epoch)
        for group in optim.param_groups:
            group["lr"] = rate * group.get("scale", 1.0)  # runs saved before scales: 1
        with torch.autocast(device.type, dtype=amp, enabled=amp is not None):
            weights = _weights(alive, rules, config)
            loss = masked_cross_entropy(model(tokens, alive), labels, weights)
        optim.zero_grad()
        scaler.scale(loss).backward()
        scaler.step(optim)
        scaler.update()
        total, count = total + loss.item(), count + 1
        bar.set_postfix(loss=f"{total / count:.4f}", refresh=False)  # at tqdm's pace
    return distributed.mean(total / max(count, 1), ranks)


def _weights(alive, rules: dict, config: TrainConfig):
    """Each player's loss weight (B, 10), or None for all 1: endgame_weight where every T
    (tokens 5-9) is dead, times bait_weight for a CT the bait rule makes stand,
    follow_weight for one with a teammate ahead that it lets walk, and push_weight for one
    with a teammate close behind (rules: RULE's masks by name)."""
    weight = {name: getattr(config, f"{name}_weight") for name in RULE}
    if config.endgame_weight == 1.0 and set(weight.values()) == {1.0}:
        return None
    endgame = 1.0 + (config.endgame_weight - 1.0) * F.every_t_dead(alive).float()
    rule = sum((weight[name] - 1.0) * rules[name].float() for name in RULE)
    return endgame[:, None] * (1.0 + rule)


def _config(model) -> ModelConfig:
    """The configuration of a model, or of the one a DDP wrapper holds."""
    return getattr(model, "module", model).config


@torch.no_grad()
def evaluate(model, dataset, batch_size, device="cpu", max_batches=None, splits=("test",)):
    """Loss, top-1 / top-5 accuracy per horizon over labelled players, and the share of
    "stand still" among the t labels, on the given splits (the test split by default). At
    the t labels of the CTs the bait rule makes stand (model.bait): their share of the t
    labels, the share of them labelled "stand still" and the model's mean probability of it;
    the same for the CTs with a teammate ahead that it lets walk (follow_*) and for those with
    a teammate close behind, which the push rule lets no timer hold (push_*)."""
    model.eval()
    loss_sum = n_batches = 0
    hits = {k: np.zeros(3) for k in (1, 5)}
    labelled = np.zeros(3)
    still = 0
    tallies = {name: {"entries": 0, "labelled_still": 0, "p_still": 0.0} for name in RULE}
    config = TrainConfig(batch_size=batch_size)
    batches = (
        b for s in splits for b in _batches(dataset, s, config, 0, 0.0, device, model.config)
    )
    for k, (tokens, alive, labels, rules) in enumerate(batches):
        if max_batches is not None and k >= max_batches:
            break
        logits = model(tokens, alive)
        loss_sum += masked_cross_entropy(logits, labels).item()
        n_batches += 1
        top5 = logits.topk(5, dim=-1).indices
        mask = labels >= 0
        still += (labels[..., 0] == STAND_STILL).sum().item()
        for name in RULE:
            _rule_scores(tallies[name], logits, labels, rules[name])
        for h in range(3):
            m = mask[..., h]
            labelled[h] += m.sum().item()
            hits[1][h] += (top5[..., h, 0] == labels[..., h])[m].sum().item()
            hits[5][h] += (top5[..., h, :] == labels[..., h, None]).any(-1)[m].sum().item()
    out = {"test_loss": loss_sum / max(n_batches, 1)}
    for k in (1, 5):
        for h, name in enumerate(("t", "t125", "t250")):
            out[f"top{k}_{name}"] = float(hits[k][h] / max(labelled[h], 1))
    out["stand_still_share"] = float(still / max(labelled[0], 1))
    for name, tally in tallies.items():
        n = max(tally["entries"], 1)
        out[f"{name}_share"] = float(tally["entries"] / max(labelled[0], 1))
        out[f"{name}_stand_still_share"] = float(tally["labelled_still"] / n)
        out[f"{name}_p_stand_still"] = float(tally["p_still"] / n)
    return out


# the bait rule's two decisions and the push rule's, as evaluate reports them: name → batch key
RULE = {"bait": "baiting", "follow": "following", "push": "pushing"}


def _rule_scores(tally: dict, logits, labels, at_players) -> None:
    """Add a batch's t labels at the given players (a bait-rule decision) to the tally."""
    at = at_players & (labels[..., 0] >= 0)
    tally["entries"] += int(at.sum())
    tally["labelled_still"] += int((labels[..., 0] == STAND_STILL)[at].sum())
    p = logits[..., 0, :].float().softmax(-1)[..., STAND_STILL]
    tally["p_still"] += float(p[at].sum())


def save_checkpoint(path: Path, model: MovementModel, optim, rows: list[dict]) -> None:
    state = {
        "schema": CHECKPOINT_SCHEMA,
        "feature_schema": F.FEATURE_SCHEMA,
        "config": model.config.to_dict(),
        "model": model.state_dict(),
        "optimizer": optim.state_dict(),
        "metrics": rows,
    }
    atomic_write(path, lambda f: torch.save(state, f))


def package_checkpoint(src: Path, dst: Path, prior_scale: float = 1.0) -> dict:
    """Write src's weights, configuration and metrics without the optimizer state (the form
    shipped with the project, a third of the size); returns the last metrics row.
    prior_scale: its route prior's weights multiplied by this (it plays as src played with
    the learned source's prior_scale; recorded in the state)."""
    state = read_checkpoint(Path(src))
    if prior_scale != 1.0:
        if not prior_scale > 0:
            raise CheckpointError(f"prior_scale must be positive, got {prior_scale:g}")
        model = model_from_checkpoint(state)
        scale_route_prior(model, prior_scale, src)
        state = {**state, "model": model.state_dict(), "prior_scale": prior_scale}
    write_shipped(state, Path(dst))
    return state["metrics"][-1] if state.get("metrics") else {}


def scale_route_prior(model: MovementModel, scale: float, source) -> None:
    """Multiply the model's route prior bonuses by scale, in place (the learned source's
    prior_scale, and a package made with one); source names the checkpoint in the error."""
    if model.route_prior is None:
        raise CheckpointError(
            f"prior_scale scales a route prior: {source} has none (it needs a positive scale "
            "and a checkpoint with a route prior; train one with mlmove model train "
            "--route-prior)"
        )
    model.route_prior.linear.weight.data.mul_(scale)


def write_shipped(state: dict, dst: Path) -> None:
    """Write a checkpoint state to dst without its optimizer state, refusing weights that do
    not load."""
    model_from_checkpoint(state)
    state = {k: v for k, v in state.items() if k != "optimizer"}
    Path(dst).parent.mkdir(parents=True, exist_ok=True)
    atomic_write(Path(dst), lambda f: torch.save(state, f))


def read_checkpoint(path: Path, check_features: bool = True) -> dict:
    """A checkpoint's saved state, refused with a CheckpointError unless it is an MLMove
    checkpoint (of today's feature schema when check_features)."""
    try:
        state = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as exc:  # torch raises several types for corrupt or unsafe files
        raise CheckpointError(f"{path} is not a loadable checkpoint: {exc}") from exc
    if not isinstance(state, dict) or state.get("schema") != CHECKPOINT_SCHEMA:
        raise CheckpointError(f"{path} is not an MLMove checkpoint of schema {CHECKPOINT_SCHEMA}")
    if check_features and state.get("feature_schema") != F.FEATURE_SCHEMA:
        raise CheckpointError(
            f"{path} was trained on feature schema {state.get('feature_schema')}; "
            f"this code makes schema {F.FEATURE_SCHEMA}"
        )
    return state


def model_from_checkpoint(state: dict, expect: ModelConfig | None = None) -> MovementModel:
    config = ModelConfig(**state["config"])
    if expect is not None and expect != config:
        raise CheckpointError(f"checkpoint holds {config}, not the expected {expect}")
    model = MovementModel(config)
    try:
        model.load_state_dict(state["model"])
    except RuntimeError as exc:
        raise CheckpointError(f"checkpoint weights do not fit {config}: {exc}") from exc
    return model.eval()


def load_model(path: Path, expect: ModelConfig | None = None) -> MovementModel:
    """The model of a checkpoint (weights only), checked against features and config."""
    return model_from_checkpoint(read_checkpoint(Path(path)), expect)


def warm_start(
    path: Path,
    *,
    motion: bool = False,
    feed_forward: int | None = None,
    stood: bool = False,
    lead: bool = False,
    route: bool = False,
    route_prior: bool = False,
    state_flags: bool = False,
    prior_defusing: bool = False,
    route_takes_over: bool = True,
) -> MovementModel:
    """A checkpoint's model to fine-tune. An older feature schema is accepted when its tokens
    are as wide as today's (the weights of the changed features are relearned) or are schema
    3's, today's without the features schema 4 appended (their weights start at zero).
    motion, stood, lead, route, route_prior, state_flags: give a HISTORY model without them the
    displacement input, the time stood still input, the teammate-ahead input (at zero weight),
    the way to the bomb (with the straight line's weights: widened, TAKES_OVER), the route
    prior, the walk, crouch and defuse flags (at zero weight); prior_defusing: split the
    prior's CT endgame group on the defuse flag (both halves start as it was).
    route_takes_over=False: an added route input starts at zero weight too (a model that
    keeps reading the straight line, the route feeding only its prior).
    feed_forward: widen every encoder layer's feed-forward to this many units
    (grown_feed_forward)."""
    state = read_checkpoint(Path(path), check_features=False)
    if state["config"].get("features") not in (F.N_FEATURES, F.N_FEATURES_SCHEMA_3):
        raise CheckpointError(
            f"{path} takes {state['config'].get('features')} features per token; a run "
            f"starts from {F.N_FEATURES} (this code's) or {F.N_FEATURES_SCHEMA_3} (schema 3's), "
            "so it cannot start a run"
        )
    model = model_from_checkpoint(state)
    try:
        config = dataclasses.replace(
            model.config,
            features=F.N_FEATURES,
            motion=model.config.motion or motion,
            stood=model.config.stood or stood,
            lead=model.config.lead or lead,
            route=model.config.route or route,
            route_prior=model.config.route_prior or route_prior,
            state_flags=model.config.state_flags or state_flags,
            prior_defusing=model.config.prior_defusing or prior_defusing,
        )
    except ValueError as exc:
        raise CheckpointError(
            f"cannot add motion, stood, state flags, lead, route, route_prior or "
            f"prior_defusing to {path}: {exc}"
        ) from exc
    model = model if config == model.config else widened(model, config, route_takes_over)
    if feed_forward is None or feed_forward == model.config.feed_forward:
        return model
    if feed_forward < model.config.feed_forward:
        raise CheckpointError(
            f"{path} has a feed-forward of {model.config.feed_forward} units; a warm start "
            f"can widen it, not narrow it to {feed_forward}"
        )
    return grown_feed_forward(model, feed_forward)


def grown_feed_forward(model: MovementModel, units: int) -> MovementModel:
    """The model with each encoder layer's feed-forward widened to `units`: the old units keep
    their weights, the new ones start with fresh input weights and zero output weights, so it
    answers as before and training grows the new units from there."""
    grown = MovementModel(dataclasses.replace(model.config, feed_forward=units))
    weights = grown.state_dict()
    for name, old in model.state_dict().items():
        new = weights[name]
        if name.endswith("linear2.weight"):
            new.zero_()
            new[:, : old.shape[1]] = old
        elif name.endswith(("linear1.weight", "linear1.bias")):
            new[: old.shape[0]] = old
        else:
            weights[name] = old
    grown.load_state_dict(weights)
    return grown.eval()


# An added route input takes over the weights of the straight line to the bomb now: a
# zero-weight input is hardly learned in a fine-tune (after 600 batches the route's columns
# had a norm of 0.17 against a median of 1.4, and the model played as before), while this
# way the model starts out reading the walk's direction where it read the straight line's.
TAKES_OVER = {
    ("route", 0): ("now", F.FEATURE_NAMES.index("bomb_direction_x")),
    ("route", 1): ("now", F.FEATURE_NAMES.index("bomb_direction_y")),
}


def widened(model: MovementModel, config: ModelConfig, take_over: bool = True) -> MovementModel:
    """The model taking config's wider input (more features, or the displacement) or an
    added route prior, the weights of the new inputs zero: it answers as before until
    training teaches it what they say. An added route input instead takes the straight
    line's weights (TAKES_OVER), whose columns start at zero, unless take_over is False."""
    wider = MovementModel(config)
    weights = model.state_dict()
    first = weights["embed.0.weight"]
    old = {name: i for i, name in enumerate(model.config.input_columns())}
    columns = config.input_columns()
    grown = first.new_zeros(len(first), config.input_width)
    for j, name in enumerate(columns):
        if name in old:
            grown[:, j] = first[:, old[name]]
    if take_over and config.route and not model.config.route:
        for new, replaced in TAKES_OVER.items():
            grown[:, columns.index(new)] = first[:, old[replaced]]
            grown[:, columns.index(replaced)] = 0.0
    weights["embed.0.weight"] = grown
    prior = weights.get("route_prior.linear.weight")
    if prior is not None and config.prior_defusing and not model.config.prior_defusing:
        endgame = prior[:, -N_DIRECTIONS:]  # the CT endgame group becomes both of its halves
        weights["route_prior.linear.weight"] = torch.cat([prior, endgame], dim=1)
    wider.load_state_dict({**wider.state_dict(), **weights})  # an added route prior: its zeros
    return wider.eval()


def _write_metrics(run: Path, rows: list[dict]) -> None:
    fields = list(dict.fromkeys(k for r in rows for k in r))  # rows of older runs lack some
    with open(run / "metrics.csv", "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=fields)
        writer.writeheader()
        writer.writerows(rows)
    from matplotlib.figure import Figure  # the object API: no pyplot state, no GUI backend

    fig = Figure(figsize=(9, 3.6))
    loss, top1 = fig.subplots(1, 2)
    epochs = [r["epoch"] for r in rows]
    loss.plot(epochs, [r["train_loss"] for r in rows], "o-", label="train")
    loss.plot(epochs, [r["test_loss"] for r in rows], "o-", label="test")
    loss.set(xlabel="epoch", ylabel="masked cross-entropy", title="loss")
    loss.legend()
    for h, name in (("t", "t"), ("t250", "t + 250 ms")):
        top1.plot(epochs, [r[f"top1_{h}"] for r in rows], "o-", label=name)
    top1.set(xlabel="epoch", ylabel="accuracy", title="test top-1")
    top1.legend()
    fig.tight_layout()
    fig.savefig(run / "loss.png", dpi=100)
