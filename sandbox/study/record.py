"""What a study records of how it was made, so a reader can reproduce it: the code (package
version, a digest of its sources, the git commit where there is one), the checkpoint of every
learned configuration, library versions and the command line."""

from __future__ import annotations

import hashlib
import importlib.metadata
import platform
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
PACKAGES = ("sandbox", "simulator", "model")
LIBRARIES = ("numpy", "torch", "viser", "trueskill", "scipy")


def sha256(path: Path) -> str:
    digest = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def code_version() -> dict:
    """The package version, a digest of every source file, and the git commit (with whether
    the tree had changes) when the code runs from a checkout."""
    digest = hashlib.sha256()
    for package in PACKAGES:
        for path in sorted((ROOT / package).rglob("*.py")):
            digest.update(path.relative_to(ROOT).as_posix().encode())
            digest.update(path.read_bytes())
    out = {
        "package": importlib.metadata.version("mlmove-sandbox"),
        "sources_sha256": digest.hexdigest(),
    }
    try:
        git = ["git", "-C", str(ROOT)]
        commit = subprocess.run(
            [*git, "rev-parse", "HEAD"], capture_output=True, text=True, check=True
        )
        dirty = subprocess.run(
            [*git, "status", "--porcelain"], capture_output=True, text=True, check=True
        )
        out |= {"git_commit": commit.stdout.strip(), "git_dirty": bool(dirty.stdout.strip())}
    except (OSError, subprocess.CalledProcessError):
        out |= {"git_commit": None}
    return out


def environment() -> dict:
    versions = {}
    for name in LIBRARIES:
        try:
            versions[name] = importlib.metadata.version(name)
        except importlib.metadata.PackageNotFoundError:
            versions[name] = None
    return {"python": sys.version.split()[0], "platform": platform.platform(), **versions}


def checkpoints(agents: list[str]) -> dict:
    """The checkpoint file and its sha256 of every configuration that plays a learned model."""
    from sandbox.agents.learned import DEFAULT_CHECKPOINT

    out = {}
    for agent in agents:
        if agent == "mlmove":
            path = DEFAULT_CHECKPOINT
            shown = path.relative_to(ROOT).as_posix() if path.is_relative_to(ROOT) else path.name
            out[agent] = {"checkpoint": shown, "sha256": sha256(path)}
    return out
