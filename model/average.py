"""Weight averages of checkpoints of one architecture (a "model soup").

Fine-tunes from one starting checkpoint that differ only in their training seed play closed
loop further apart than one checkpoint over evaluation seeds (model card, session 29); the
average of their weights is one model of the same size and inference cost that pools them.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

from model.train import CheckpointError, model_from_checkpoint, read_checkpoint, write_shipped


def average_checkpoints(
    sources: Sequence[Path], out: Path, weights: Sequence[float] | None = None
) -> dict:
    """Write to out the weighted mean of the sources' weights (equal weights by default) in
    the shipped form (no optimizer state); returns what it recorded of the average."""
    sources = [Path(s) for s in sources]
    if len(sources) < 2:
        raise ValueError(f"averaging needs two or more checkpoints, got {len(sources)}")
    weights = _normalised(weights, len(sources))
    states = [read_checkpoint(s) for s in sources]
    first = model_from_checkpoint(states[0]).config
    for path, state in zip(sources[1:], states[1:], strict=True):
        try:
            model_from_checkpoint(state, expect=first)
        except CheckpointError as exc:
            raise CheckpointError(f"{path} cannot be averaged with {sources[0]}: {exc}") from exc
    averaged = {
        name: sum(w * s["model"][name].double() for w, s in zip(weights, states, strict=True))
        for name in states[0]["model"]
    }
    averaged = {name: t.to(states[0]["model"][name].dtype) for name, t in averaged.items()}
    record = {"sources": [str(s) for s in sources], "weights": weights}
    write_shipped({**states[0], "model": averaged, "metrics": [], "averaged_from": record}, out)
    return record


def _normalised(weights: Sequence[float] | None, n: int) -> list[float]:
    if weights is None:
        return [1.0 / n] * n
    if len(weights) != n:
        raise ValueError(f"{len(weights)} weights for {n} checkpoints; give one per checkpoint")
    if any(w < 0 for w in weights) or sum(weights) <= 0:
        raise ValueError(f"weights {list(weights)} must be ≥ 0 with a positive sum")
    total = float(sum(weights))
    return [float(w) / total for w in weights]
