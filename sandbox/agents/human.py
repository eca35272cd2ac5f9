"""The human movement source: the player's keys and mouse come from outside (the sandbox
service sets them each tick), so this source proposes no movement and the agent system passes
the human's command through untouched."""

from __future__ import annotations

import numpy as np

from simulator.api import Command

from .view import TeamView


class Human:
    controls_everything = True  # the behaviour tree does not run for these players

    def __init__(self, world=None, rng=None):
        self.commands: dict[str, Command] = {}

    def reset(self) -> None:
        self.commands = {}

    def set_command(self, name: str, command: Command) -> None:
        self.commands[name] = command

    def query(self, view: TeamView) -> dict[str, np.ndarray]:
        return {}
