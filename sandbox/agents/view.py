"""What a movement source sees: one team's view of the game at a decision."""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from simulator.api import Observation
from simulator.map import Map

from .coordinator import TeamCoordinator


@dataclass
class TeamView:
    world: Map
    team: str
    obs: Observation
    coordinator: TeamCoordinator
    players: list[str]  # the players this source moves
    now: float
    seen: np.ndarray  # (10, 10) enemy in view
    heard: list[tuple[np.ndarray, float]]  # (position, time) of recent enemy shots
    moves: dict[str, int]  # each player's current movement class

    def slot(self, name: str) -> int:
        return self.obs.names.index(name)

    def speed(self, name: str) -> float:
        return float(np.hypot(*self.obs.velocity[self.slot(name), :2]))

    @functools.cached_property
    def possible_xy(self) -> np.ndarray:
        """(k, 2) centres of the areas where some enemy may be (once per decision)."""
        return self.world.centres[self.coordinator.possible_anywhere(), :2]
