"""The human movement source: the player's keys and mouse come from outside (the sandbox
service sets them each tick), so this source proposes no movement and the agent system passes
the human's command through untouched."""

from __future__ import annotations

import numpy as np

from simulator.api import Command

from .source import MovementSource
from .view import TeamView


class HumanMove(MovementSource):
    drives_keys = True  # the behaviour tree does not run for these players

    def __init__(self, world=None, rng=None):
        super().__init__(world, rng)
        self.commands: dict[str, Command] = {}

    def reset(self) -> None:
        self.commands = {}

    def set_command(self, name: str, command: Command) -> None:
        self.commands[name] = command

    def command(self, name: str) -> Command | None:
        return self.commands.get(name)

    def query(self, view: TeamView) -> dict[str, np.ndarray]:
        return {}
