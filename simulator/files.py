"""Writing files so that nothing half-written is ever left under the final name."""

from __future__ import annotations

import json
import os
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import BinaryIO


def atomic_write(path: Path, write: Callable[[BinaryIO], object]) -> None:
    """Call write(f) on a temporary file beside `path`, then rename it into place (mode 0644).
    On any failure the temporary file is removed and `path` is left as it was."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as f:
            write(f)
        os.chmod(tmp, 0o644)  # mkstemp creates 0600
        Path(tmp).replace(path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def write_json(path: Path, value, indent: int = 1) -> None:
    """JSON to `path`, atomically (see atomic_write)."""
    text = json.dumps(value, indent=indent).encode()
    atomic_write(path, lambda f: f.write(text))


def data_dir() -> Path:
    """Where the programs keep what users make (clips, saved scenarios): $MLMOVE_DATA, else
    $XDG_DATA_HOME/mlmove, else ~/.local/share/mlmove. Never the package or the working tree."""
    if os.environ.get("MLMOVE_DATA"):
        return Path(os.environ["MLMOVE_DATA"])
    base = os.environ.get("XDG_DATA_HOME") or Path.home() / ".local" / "share"
    return Path(base) / "mlmove"
