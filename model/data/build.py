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
from .similarity import propagate_labels, round_from_trace
from .store import DatasetWriter


def is_imported(trace: Trace) -> bool:
    source = str(trace.meta.get("source", ""))
    return source.startswith(("awpy", "cs2 demo"))


def strategy_labels(traces: dict[str, Trace], given: dict[str, int]) -> dict[str, dict]:
    """{trace name: {"strategy": 0/1, "strategy_from": how}} for every trace."""
    bad = {k: v for k, v in given.items() if v not in (0, 1)}
    if bad:
        raise ValueError(f"strategy labels must be 1 (push) or 0 (save), got {bad}")
    out = {
        n: {"strategy": 1, "strategy_from": "simulator"}
        for n, t in traces.items()
        if not is_imported(t)
    }
    imported = {n: t for n, t in traces.items() if is_imported(t)}
    labelled = {n: (round_from_trace(t), given[n]) for n, t in imported.items() if n in given}
    for n in labelled:
        out[n] = {"strategy": given[n], "strategy_from": "hand"}
    rest = {n: round_from_trace(t) for n, t in imported.items() if n not in given}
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
    paths = sorted(Path(trace_dir).glob("*.parquet"))
    if not paths:
        raise FileNotFoundError(f"no traces (*.parquet) in {trace_dir}")
    traces = {p.stem: Trace.load(p) for p in paths}
    labels = strategy_labels(traces, given)
    writer = DatasetWriter(out, source=f"traces from {trace_dir}", split_seed=split_seed)
    for name, trace in traces.items():
        if name not in writer.done:
            writer.add(name, curate(trace, world, labels[name]["strategy"]), labels[name])
    writer.close()
    return writer.manifest["counts"]
