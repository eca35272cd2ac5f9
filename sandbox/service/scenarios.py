"""Scenario files by name: the shipped ones (read-only) and those saved in the data folder."""

from __future__ import annotations

from pathlib import Path

from simulator.scenario import bundled_scenarios


def saved_scenarios(folder: Path) -> dict[str, Path]:
    return {p.stem: p for p in sorted(Path(folder).glob("*.json"))}


def startable_scenarios(folder: Path) -> dict[str, Path]:
    """Every scenario a session can start from by name; a shipped name wins."""
    return {**saved_scenarios(folder), **bundled_scenarios()}
