"""Compare the project's area visibility with the engine-traced reference (measuring only)."""

from __future__ import annotations

import gzip
from pathlib import Path

import numpy as np

from ._errors import MapError


def read_area_vis(path: Path, n_areas: int) -> np.ndarray:
    """The csknow area PVS (SPEC §2): n equal rows of bits, LSB first within each byte;
    symmetrised (OR with its transpose) because the trace is only 90% symmetric."""
    try:
        raw = gzip.decompress(Path(path).read_bytes())
    except (OSError, EOFError) as exc:
        raise MapError(f"cannot read reference visibility {path}: {exc}") from exc
    row_bytes = len(raw) // n_areas
    if len(raw) % n_areas or row_bytes * 8 < n_areas:
        raise MapError(f"{path} holds {len(raw)} bytes: not {n_areas} rows of >= {n_areas} bits")
    bits = np.unpackbits(
        np.frombuffer(raw, np.uint8).reshape(n_areas, row_bytes), axis=1, bitorder="little"
    )[:, :n_areas].astype(bool)
    vis = bits | bits.T
    np.fill_diagonal(vis, False)
    return vis


def compare_pvs(ours: np.ndarray, reference: np.ndarray) -> dict[str, float]:
    """Precision, recall and F1 of our visible pairs (upper triangle) against the reference."""
    iu = np.triu_indices(len(ours), 1)
    p, r = ours[iu], reference[iu]
    tp = float((p & r).sum())
    precision = tp / max(p.sum(), 1)
    recall = tp / max(r.sum(), 1)
    f1 = 2 * precision * recall / max(precision + recall, 1e-12)
    return {
        "precision": precision,
        "recall": recall,
        "f1": f1,
        "pairs": int(len(p)),
        "visible_reference": int(r.sum()),
        "visible_ours": int(p.sum()),
    }
