"""Datasets on disk: NumPy shards plus a manifest, a round-grouped seeded split, and a loader
that streams shards into torch batches without loading everything into memory.

Layout of a dataset folder:
  manifest.json       schema versions, feature names, source, per-round entries and counts
  shard-00000.npz     raw (S, 10, N_RAW) float32, labels (S, 10, 3) int16, alive (S, 10),
                      round (S,) int32 index into the manifest's rounds, tick (S,) int32,
                      flags (S, 10, k) bool, features.STATE_FLAGS (datasets whose manifest
                      names them under "flags"; older ones lack it)
"""

from __future__ import annotations

import hashlib
import json
import zipfile
from collections.abc import Iterator, Sequence
from pathlib import Path

import numpy as np

from model import features as F
from model.bait import PUSH_SPACING, bomb_distances, decisions, pushing
from model.route import route_inputs
from simulator.files import atomic_write, write_json
from simulator.map import load_map

from .curate import Samples
from .labels import HORIZONS, MISSING

DATASET_SCHEMA = 1
LABEL_SCHEMA = 2  # 2: released keys stand still at any speed (labels.coasting)
SHARD_SAMPLES = 20_000


class DatasetError(ValueError):
    """A dataset folder that is missing, foreign or of another schema; names the problem."""


def split_of(round_id: str, seed: int, test_fraction: float) -> str:
    """'train' or 'test' for a round: a hash of (seed, id), so the split is stable whatever the
    order in which rounds arrive or how often generation resumes."""
    h = int.from_bytes(hashlib.sha256(f"{seed}:{round_id}".encode()).digest()[:8], "big")
    return "test" if h / 2**64 < test_fraction else "train"


class DatasetWriter:
    """Appends rounds to a dataset folder; a shard and the manifest are written atomically
    whenever SHARD_SAMPLES accumulate (and on close), so an interrupted run loses at most the
    rounds of the unwritten shard, and `done` tells a resumed run what to skip."""

    def __init__(self, folder: Path, source: str, split_seed: int = 0, test_fraction: float = 0.2):
        self.folder = Path(folder)
        self.folder.mkdir(parents=True, exist_ok=True)
        path = self.folder / "manifest.json"
        if path.exists():
            check_shards(self.folder)  # resume only over a dataset that can be trained on
            self.manifest = read_manifest(self.folder)
        else:
            self.manifest = {
                "schema": DATASET_SCHEMA,
                "raw_schema": F.RAW_SCHEMA,
                "label_schema": LABEL_SCHEMA,
                "raw_names": list(F.RAW_NAMES),
                "source": source,
                "split": {"seed": split_seed, "test_fraction": test_fraction},
                "flags": list(F.STATE_FLAGS),  # every shard holds these state flags
                "rounds": [],
                "shards": [],
            }
        self._buffer: list[tuple[int, Samples, dict]] = []

    @property
    def done(self) -> set[str]:
        return {r["id"] for r in self.manifest["rounds"]}

    def add(self, round_id: str, samples: Samples, info: dict | None = None) -> None:
        split = self.manifest["split"]
        index = len(self.manifest["rounds"]) + len(self._buffer)
        entry = {
            "id": round_id,
            "samples": len(samples),
            "split": split_of(round_id, split["seed"], split["test_fraction"]),
            **(info or {}),
        }
        self._buffer.append((index, samples, entry))
        if sum(len(s) for _, s, _ in self._buffer) >= SHARD_SAMPLES:
            self.flush()

    def flush(self) -> None:
        if not self._buffer:
            return
        name = f"shard-{len(self.manifest['shards']):05d}.npz"
        parts = [s for _, s, _ in self._buffer]
        arrays = {
            "raw": np.concatenate([s.raw for s in parts]),
            "labels": np.concatenate([s.labels for s in parts]),
            "alive": np.concatenate([s.alive for s in parts]),
            "round": np.concatenate([np.full(len(s), i, np.int32) for i, s, _ in self._buffer]),
            "tick": np.concatenate([s.tick for s in parts]),
            "flags": np.concatenate([s.flags for s in parts]),
        }
        atomic_write(self.folder / name, lambda f: np.savez(f, **arrays))
        for *_, entry in self._buffer:
            self.manifest["rounds"].append({**entry, "shard": name})
        self.manifest["shards"].append({"file": name, "samples": int(len(arrays["tick"]))})
        self.manifest["counts"] = counts(self.manifest)
        write_json(self.folder / "manifest.json", self.manifest)
        self._buffer = []

    close = flush


def check_shards(folder: Path) -> None:
    """Every shard of the manifest reads back whole. Shards are written atomically, so a bad
    one was damaged later; readers refuse it up front instead of failing half-way."""
    folder = Path(folder)
    for shard in read_manifest(folder)["shards"]:
        path = folder / shard["file"]
        ticks = load_shard(path, ("tick",))["tick"]
        if len(ticks) != shard["samples"]:
            raise DatasetError(
                f"{path} holds {len(ticks)} samples, the manifest says {shard['samples']}"
            )


def counts(manifest: dict) -> dict:
    out = {"rounds": len(manifest["rounds"]), "samples": 0, "train": 0, "test": 0}
    for r in manifest["rounds"]:
        out["samples"] += r["samples"]
        out[r["split"]] += r["samples"]
    return out


def read_manifest(folder: Path) -> dict:
    path = Path(folder) / "manifest.json"
    try:
        manifest = json.loads(path.read_text())
    except FileNotFoundError as exc:
        raise DatasetError(f"{folder} is not a dataset: no manifest.json") from exc
    except json.JSONDecodeError as exc:
        raise DatasetError(f"{path} is not valid JSON: {exc}") from exc
    for key, want in (
        ("schema", DATASET_SCHEMA),
        ("raw_schema", F.RAW_SCHEMA),
        ("label_schema", LABEL_SCHEMA),
    ):
        if manifest.get(key) != want:
            raise DatasetError(f"{path}: {key} is {manifest.get(key)!r}, this code reads {want}")
    return manifest


def iterate_batches(
    folders: Path | Sequence[Path],
    split: str,
    batch_size: int,
    seed: int = 0,
    shuffle: bool = True,
    position_noise: float = 0.0,
    noise_scope: str = "all",
    history: bool = False,
    share: tuple[int, int] = (0, 1),
    motion: bool = False,
    stood: bool = False,
    lead: bool = False,
    route: bool = False,
    state_flags: bool = False,
) -> Iterator[dict[str, np.ndarray]]:
    """Batches of one split of one dataset or several (aggregated, as DAgger trains), one
    shard in memory at a time: tokens (B, 10, N_FEATURES), labels (B, 10, 3) int64 (MISSING
    masked), alive (B, 10), baiting and following (B, 10): the CTs model.bait makes stand
    and those with a teammate ahead it lets walk; pushing (B, 10): the CTs its push rule
    (at the demonstrator's default spacing) lets no timer hold. Shards (of all the datasets) and the
    samples within each are shuffled with the seed, so samples mix across the rounds of a
    shard.
    position_noise: std (world units) of Gaussian noise added to positions before encoding;
    a player's sample and its history sample get the same offset, so the noise moves the
    pair and leaves the displacement between them as it was played. noise_scope "all"
    noises everything read off the positions; "encoding" only the position encoding, so the
    bomb's direction and distance, the lead and the route are the played ones (σ 20 puts the
    route in another 22.5° bin for over half of the CT samples, MODEL_CARD session 43).
    history: tokens (B, 10, 2 × N_FEATURES), each sample followed by the one 125 ms before it
    in its round (itself where there is none), as the HISTORY ablation reads them; motion:
    then the displacement between them (features.with_history); stood: then how many
    decisions each player had stood still in a row (_stood_counts); lead: then the nearest
    teammate ahead (features.lead_inputs); route: then the way to the bomb (model.route);
    state_flags: then whether each player walks, crouches and defuses (features.state_flags),
    which only datasets made since they were recorded hold.
    share: (rank, world) of data-parallel training: this rank's shards, every world-th one."""
    if split not in ("train", "test"):
        raise DatasetError(f"split must be 'train' or 'test', got {split!r}")
    rng = np.random.default_rng(seed)
    shards = []
    for folder in dataset_folders(folders):
        manifest = read_manifest(folder)
        if state_flags and manifest.get("flags") != list(F.STATE_FLAGS):
            raise DatasetError(
                f"{folder} records the state flags {manifest.get('flags')}, not "
                f"{list(F.STATE_FLAGS)} (it was made before they were): a --state-flags model "
                "needs a dataset made again by mlmove data generate or data dagger"
            )
        in_split = np.array([r["split"] == split for r in manifest["rounds"]], dtype=bool)
        shards += [(folder / s["file"], in_split) for s in manifest["shards"]]
    shards = shards[share[0] :: share[1]]
    order = rng.permutation(len(shards)) if shuffle else range(len(shards))
    for k in order:
        path, in_split = shards[k]
        data = load_shard(path, SHARD_ARRAYS + (("flags",) if state_flags else ()))
        keep = np.flatnonzero(in_split[data["round"]])
        previous = _previous_samples(data["round"], data["tick"])
        counts = _stood_counts(data["raw"], previous) if stood else None
        baits, follows, pushes = _rule_masks(data["raw"], previous)
        if shuffle:
            rng.shuffle(keep)
        for start in range(0, len(keep), batch_size):
            idx = keep[start : start + batch_size]
            raw = data["raw"][idx]
            offset = rng.normal(0.0, position_noise, raw[..., :3].shape) if position_noise else 0
            tokens, read = _noised_tokens(raw, offset, noise_scope)
            if history:
                before, _ = _noised_tokens(data["raw"][previous[idx]], offset, noise_scope)
                stood_for = None if counts is None else counts[idx]
                way = route_inputs(load_map(), read) if route else None
                flags = data["flags"][idx] if state_flags else None
                tokens = F.with_history(tokens, before, motion, stood_for, lead, way, flags)
            yield {
                "tokens": tokens,
                "labels": data["labels"][idx].astype(np.int64),
                "alive": data["alive"][idx],
                "baiting": baits[idx],
                "following": follows[idx],
                "pushing": pushes[idx],
            }


def dataset_folders(folders: Path | Sequence[Path]) -> list[Path]:
    """One dataset folder or several, as a list of paths."""
    if isinstance(folders, str | Path):
        return [Path(folders)]
    return [Path(f) for f in folders]


def _noised_tokens(raw: np.ndarray, offset, scope: str) -> tuple[np.ndarray, np.ndarray]:
    """Tokens of positions moved by offset, on every feature ("all") or only the position
    encoding ("encoding"), and the raw values the other inputs (the route) read: the moved
    ones or the played ones."""
    if scope == "all":
        shifted = _shifted(raw, offset)
        return F.expand(shifted), shifted
    tokens = F.expand(raw)
    tokens[..., : F.POSITION_WIDTH] = F.encode_positions(raw[..., :3] + offset)
    return tokens, raw


def _shifted(raw: np.ndarray, offset) -> np.ndarray:
    raw = raw.copy()
    raw[..., :3] += offset
    return raw


def _previous_samples(rounds: np.ndarray, ticks: np.ndarray) -> np.ndarray:
    """Index of the sample 125 ms (two 16 Hz steps) earlier in the same round, as the live
    agent pairs each query with its previous one, or the sample itself where there is none (a
    round's samples are contiguous and in tick order within a shard)."""
    idx = np.arange(len(rounds))
    prev = np.maximum(idx - HORIZONS[1], 0)
    ok = (rounds[prev] == rounds) & (ticks[prev] < ticks) & (idx >= HORIZONS[1])
    return np.where(ok, prev, idx)


def _rule_masks(raw: np.ndarray, previous: np.ndarray) -> tuple[np.ndarray, ...]:
    """(S, 10) bool each: the CTs the stalled-leader bait rule makes stand, those it lets
    follow (model.bait.decisions; a player with no sample 125 ms before closed nothing), and
    those with a teammate close behind (model.bait.pushing, at the default spacing)."""
    pos, bomb, alive, is_t = raw[..., :3], raw[..., -3:], raw[..., 3] > 0.5, raw[..., 4] > 0.5
    to_bomb = bomb_distances(pos, bomb)
    closed = to_bomb[previous] - to_bomb
    baits, follows = decisions(pos, bomb, closed, alive, is_t)
    return baits, follows, pushing(pos, bomb, alive, is_t, PUSH_SPACING)


def _stood_counts(raw: np.ndarray, previous: np.ndarray) -> np.ndarray:
    """(S, 10) decisions each player had stood still in a row at each sample, counted as the
    live agent counts its queries (features.stood_steps), along the samples 125 ms apart."""
    idx = np.arange(len(previous))
    moved = np.linalg.norm(raw[:, :, :3] - raw[previous, :, :3], axis=-1)
    still = (moved < F.STILL_BELOW) & (previous != idx)[:, None]
    count, active, at = np.zeros(still.shape, np.int64), still.copy(), idx
    for _ in range(F.STOOD_STEPS):
        count += active
        at = previous[at]
        active &= still[at]
    return count


SHARD_ARRAYS = ("raw", "labels", "alive", "round", "tick")


def load_shard(path: Path, names: Sequence[str] = SHARD_ARRAYS) -> dict[str, np.ndarray]:
    """A shard's arrays; a missing, truncated or foreign file is a DatasetError naming it."""
    try:
        with np.load(path) as shard:
            return {k: shard[k] for k in names}
    except (OSError, ValueError, KeyError, EOFError, zipfile.BadZipFile) as exc:
        raise DatasetError(f"{path} is unreadable (truncated or not a shard): {exc}") from None


def labelled_players(labels: np.ndarray) -> int:
    return int((labels[..., 0] != MISSING).sum())
