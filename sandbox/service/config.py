"""The service's settings."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from simulator.files import data_dir

LOOPBACK_HOSTS = ("127.0.0.1", "localhost")


@dataclass(frozen=True)
class ServiceConfig:
    """Clips and saved scenarios live in the data folder (simulator.files.data_dir) unless
    given; the shipped scenarios are read-only."""

    clips_dir: Path = field(default_factory=lambda: data_dir() / "clips")
    scenarios_dir: Path = field(default_factory=lambda: data_dir() / "scenarios")
    max_sessions: int = 4
    max_clips: int = 100
    max_scenarios: int = 200
    # Host headers answered: a page on another site that resolves its own name to this machine
    # (DNS rebinding) sends that name and is refused. "*" allows any.
    allowed_hosts: tuple[str, ...] = LOOPBACK_HOSTS
