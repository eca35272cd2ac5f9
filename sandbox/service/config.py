"""The service's settings."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from simulator.files import data_dir


@dataclass(frozen=True)
class ServiceConfig:
    """Clips and saved scenarios live in the data folder (simulator.files.data_dir) unless
    given; the shipped scenarios are read-only."""

    clips_dir: Path = field(default_factory=lambda: data_dir() / "clips")
    scenarios_dir: Path = field(default_factory=lambda: data_dir() / "scenarios")
    max_sessions: int = 4
    max_clips: int = 100
    max_scenarios: int = 200
