"""Traces on disk -> a dataset, with push/save strategy labels.

Rounds from our simulator are push. Imported real rounds take hand-given labels where a
labels file has them, and otherwise the label of their nearest hand-labelled round under
DTWADE (SPEC §7).
"""

from __future__ import annotations

from pathlib import Path

from simulator.map import Map
from simulator.trace import Trace

from .curate import curate
from .similarity import Round, propagate_labels, round_from_trace
from .store import DatasetWriter


def is_imported(trace: Trace) -> bool:
    source = str(trace.meta.get("source", ""))
    return source.startswith(("awpy", "cs2 demo"))


def strategy_labels(rounds: dict[str, Round | None], given: dict[str, int]) -> dict[str, dict]:
    """{trace name: {"strategy": 0/1, "strategy_from": how}} for every trace; `rounds` holds
    each imported trace's Round (None for our simulator's rounds, which are push)."""
    bad = {k: v for k, v in given.items() if v not in (0, 1)}
    if bad:
        raise ValueError(f"strategy labels must be 1 (push) or 0 (save), got {bad}")
    out = {n: {"strategy": 1, "strategy_from": "simulator"} for n, r in rounds.items() if r is None}
    imported = {n: r for n, r in rounds.items() if r is not None}
    labelled = {n: (r, given[n]) for n, r in imported.items() if n in given}
    for n in labelled:
        out[n] = {"strategy": given[n], "strategy_from": "hand"}
    rest = {n: r for n, r in imported.items() if n not in given}
    if rest and not labelled:
        raise ValueError(
            f"{len(rest)} imported round(s) need at least one hand-given push/save "
            "label to propagate from (a labels file: {trace name: 1 or 0})"
        )
    if rest:
        for n, (value, nearest, dist) in propagate_labels(rest, labelled).items():
            out[n] = {"strategy": value, "strategy_from": f"dtwade {nearest} ({dist:.0f})"}
    return out


def build_dataset(
    trace_dir: Path, out: Path, world: Map, given: dict[str, int], split_seed: int = 0
) -> dict:
    """Two passes over the traces, one in memory at a time: the strategy labels (which need
    only the imported rounds' 16 Hz trajectories), then curation."""
    paths = sorted(Path(trace_dir).glob("*.parquet"))
    if not paths:
        raise FileNotFoundError(f"no traces (*.parquet) in {trace_dir}")
    labels = strategy_labels({p.stem: _round_if_imported(Trace.load(p)) for p in paths}, given)
    writer = DatasetWriter(out, source=f"traces from {trace_dir}", split_seed=split_seed)
    for path in paths:
        name = path.stem
        if name not in writer.done:
            trace = Trace.load(path)
            writer.add(name, curate(trace, world, labels[name]["strategy"]), labels[name])
    writer.close()
    return writer.manifest["counts"]


def _round_if_imported(trace: Trace) -> Round | None:
    return round_from_trace(trace) if is_imported(trace) else None
