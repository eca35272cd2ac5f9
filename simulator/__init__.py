"""The world: de_dust2 map, physics, combat, retakes rules, the Agent API and traces."""

import hashlib
import os
from pathlib import Path

import numba


def _key_numba_cache_on_sources() -> None:
    """Numba's on-disk cache checks only the file of each compiled function, not the files of
    the functions it calls, so a changed physics kernel would leave a stale cached step kernel.
    Keying the cache folder on every simulator source file makes any change recompile."""
    root = Path(__file__).parent
    digest = hashlib.sha256()
    for path in sorted(root.rglob("*.py")):
        digest.update(path.read_bytes())
    base = Path(os.environ.get("MLMOVE_CACHE", Path.home() / ".cache" / "mlmove"))
    numba.config.CACHE_DIR = str(base / "numba" / digest.hexdigest()[:16])


_key_numba_cache_on_sources()
