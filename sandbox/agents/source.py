"""The movement-source interface: what every source of movement (the learned model, the
RuleMove and GameBot baselines, the demonstrator, a human, idle) implements, and the registry
of sources by name that the agent system, the CLI and the service read."""

from __future__ import annotations

from collections.abc import Callable
from typing import ClassVar

import numpy as np

from simulator.api import Command, Observation
from simulator.map import Map

from .view import TeamView


class MovementSource:
    """One instance moves the players of one team that use it (or both teams, when
    `shared_across_teams` and their options agree), for one round at a time.

    query() is called every 125 ms with the team's view and answers, for each of the view's
    players, a distribution over the movement classes (model.movement); the agent system
    samples the class the behaviour tree then moves by."""

    shared_across_teams: ClassVar[bool] = False  # one query can serve both teams
    acting_horizon: int = 0  # the row of model_distribution that query() answers from
    drives_keys: ClassVar[bool] = False  # commands come from outside; no behaviour tree runs

    def __init__(self, world: Map, rng: np.random.Generator):
        self.world, self.rng = world, rng

    def reset(self) -> None:
        """Forget the round (the agent system calls it with a fresh round)."""

    def observe(self, obs: Observation) -> None:
        """See the game at every tick the agents think (before any query that tick)."""

    def query(self, view: TeamView) -> dict[str, np.ndarray]:
        raise NotImplementedError

    def command(self, name: str) -> Command | None:
        """A `drives_keys` source's latest command for a player (None: none yet)."""
        return None

    def model_distribution(self, slot: int) -> np.ndarray | None:
        """(3, N_CLASSES) the last model distribution for a player slot (t, +125, +250 ms),
        None for sources that are not a model."""
        return None


SourceFactory = Callable[..., MovementSource]  # (world, rng, **options) -> MovementSource
