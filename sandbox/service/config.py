"""The service's settings."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

SCENARIO_DIR = Path(__file__).resolve().parents[2] / "scenarios"


@dataclass(frozen=True)
class ServiceConfig:
    clips_dir: Path = Path("clips")
    scenarios_dir: Path = SCENARIO_DIR  # where "save as scenario" writes
    max_sessions: int = 4
    max_clips: int = 100
