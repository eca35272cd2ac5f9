"""MLMove: the learned movement model as a movement source (dissertation ch. 6).

One instance serves both teams of a game when their options agree: at each 125 ms decision
it makes one query for all living players (ONNX Runtime, one thread), answers each team from
it, and keeps every player's distribution over the movement classes for the viewer.
"""

from __future__ import annotations

from functools import lru_cache
from pathlib import Path

import numpy as np

from model.data.labels import HORIZONS
from model.features import with_history
from model.infer import FastPolicyModel
from model.live import LiveFeatures
from model.movement import N_CLASSES, one_hot
from simulator.api import Observation
from simulator.constants import PLAYER_SLOTS
from simulator.map import Map

from .source import MovementSource
from .view import TeamView

DEFAULT_CHECKPOINT = Path(__file__).resolve().parents[2] / "model" / "checkpoints" / "default.pt"


@lru_cache(maxsize=4)
def _policy_model(checkpoint: str, temperature: float) -> FastPolicyModel:
    from model.train import load_model  # torch import only when the model is used

    return FastPolicyModel(load_model(Path(checkpoint)), temperature)


class LearnedMove(MovementSource):
    """query(view) → each of the view's players' distribution over the movement classes at t.
    argmax: answer the most likely class (one-hot) instead of the distribution to sample."""

    shared_across_teams = True

    def __init__(
        self,
        world: Map,
        rng: np.random.Generator,
        checkpoint: str | Path = DEFAULT_CHECKPOINT,
        temperature: float = 1.0,
        argmax: bool = False,
    ):
        if temperature <= 0:
            raise ValueError(f"temperature must be positive, got {temperature}")
        super().__init__(world, rng)
        self.model = _policy_model(str(checkpoint), float(temperature))
        self.argmax = argmax
        self.reset()

    def reset(self) -> None:
        self.features = LiveFeatures(self.world)
        self._previous: np.ndarray | None = None  # last query's tokens (HISTORY models)
        self.distribution = np.zeros((PLAYER_SLOTS, len(HORIZONS), N_CLASSES), np.float32)
        self._queried_at = -1

    def observe(self, obs: Observation) -> None:
        self.features.observe(obs)

    def model_distribution(self, slot: int) -> np.ndarray:
        return self.distribution[slot]

    def query(self, view: TeamView) -> dict[str, np.ndarray]:
        obs = view.obs
        if self._queried_at != obs.tick:
            alive = obs.alive & obs.present
            self.distribution = self.model.query(self.tokens(obs), alive)
            self._queried_at = obs.tick
        out = {}
        for name in view.players:
            p = self.distribution[view.slot(name), 0]
            out[name] = one_hot(int(np.argmax(p))) if self.argmax else p
        return out

    def prefill(self, tick: int, distribution: np.ndarray) -> None:
        """Take this tick's (10, 3, N_CLASSES) distribution from a query batched across games (call
        observe and tokens first); the decision at this tick then makes no query of its own."""
        self.distribution, self._queried_at = distribution, tick

    def tokens(self, obs: Observation) -> np.ndarray:
        """This tick's model input (with the previous query's tokens for HISTORY models)."""
        tokens = self.features.tokens(obs)
        if not self.model.model.config.history:
            return tokens
        before, self._previous = self._previous, tokens
        return with_history(tokens, before)
