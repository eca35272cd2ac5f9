"""The idle movement source: players hold their position (they still aim and fire)."""

from __future__ import annotations

import numpy as np

from .movement import STAND_STILL, one_hot
from .view import TeamView


class Idle:
    def __init__(self, world=None, rng=None):
        pass

    def reset(self) -> None:
        pass

    def query(self, view: TeamView) -> dict[str, np.ndarray]:
        return {name: one_hot(STAND_STILL) for name in view.players}
