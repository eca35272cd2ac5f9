"""A disk cache for arrays that are slow to derive (area visibility, walking distances)."""

from __future__ import annotations

import hashlib
import os
from collections.abc import Callable
from pathlib import Path

import numpy as np

from simulator.files import atomic_write


def cache_dir() -> Path:
    """$MLMOVE_CACHE, else ~/.cache/mlmove."""
    return Path(os.environ.get("MLMOVE_CACHE", Path.home() / ".cache" / "mlmove"))


def cached_arrays(
    name: str, key: str, compute: Callable[[], dict[str, np.ndarray]]
) -> dict[str, np.ndarray]:
    """Arrays stored under name + hash(key); computed and written atomically on a miss or when
    the stored file is unreadable."""
    path = cache_dir() / f"{name}-{hashlib.sha256(key.encode()).hexdigest()[:16]}.npz"
    try:
        with np.load(path) as stored:
            return {k: stored[k] for k in stored.files}
    except (OSError, ValueError, EOFError):
        pass
    arrays = compute()
    atomic_write(path, lambda f: np.savez(f, **arrays))
    return arrays
