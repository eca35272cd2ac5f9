"""The idle movement source: players hold their position (they still aim and fire)."""

from __future__ import annotations

import numpy as np

from model.movement import STAND_STILL, one_hot

from .source import MovementSource
from .view import TeamView


class Idle(MovementSource):
    def query(self, view: TeamView) -> dict[str, np.ndarray]:
        return {name: one_hot(STAND_STILL) for name in view.players}
