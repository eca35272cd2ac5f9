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
from model.features import expand, state_flags, stood_steps, stood_still, with_history
from model.infer import FastPolicyModel
from model.live import LiveFeatures
from model.movement import N_CLASSES, STAND_STILL, class_at, one_hot, statures_of
from model.route import route_inputs
from simulator.api import Observation
from simulator.constants import PLAYER_SLOTS
from simulator.map import Map

from .source import MovementSource
from .view import TeamView

DEFAULT_CHECKPOINT = Path(__file__).resolve().parents[2] / "model" / "checkpoints" / "default.pt"


@lru_cache(maxsize=4)
def _policy_model(
    checkpoint: str, temperature: float, endgame: float | None, prior_scale: float = 1.0
) -> FastPolicyModel:
    from model.train import load_model, scale_route_prior  # torch only when the model is used

    model = load_model(Path(checkpoint))
    if prior_scale != 1.0:
        scale_route_prior(model, prior_scale, checkpoint)
    return FastPolicyModel(model, temperature, endgame)


class LearnedMove(MovementSource):
    """query(view) → each of the view's players' distribution over the movement classes at t.
    argmax: answer the most likely class (one-hot) instead of the distribution to sample.
    hold: mean number of decisions a player keeps its sampling quantile (1: a fresh draw at
    every decision, as trained). Each decision still follows the model's distribution, but
    consecutive ones agree where it is mixed (wait or go, this route or that), the way the
    demonstrator's hidden plans make its moves agree. endgame_temperature: the temperature
    once every T is dead (None: temperature), where the model is flatter than its labels.
    stature_hold: mean number of moving decisions a player keeps its stature quantile: the
    class is drawn as trained, then its stature is the one at that quantile among the
    statures of the drawn direction. Each decision's stature still follows the model, but a
    player walks or runs where the model is torn the way the demonstrator does, by a draw
    that lasts (a round's, for a large K) instead of a coin flipped every 125 ms.
    move_hold: mean number of decisions a player keeps its quantile for standing still or
    moving (the class among the moving ones is then drawn as hold says): where the model is
    torn between waiting and going, consecutive decisions agree, so stops and runs last.
    With SOUP12 all the holds play worse (MODEL_CARD, session 47): a motion model already
    reads its own speed and stops, so a held quantile counts that persistence twice.
    prior_scale: multiply a route prior's bonuses (net.RoutePrior) by this. The prior is fit
    on the teacher's states (and DAgger's), where the rest of the model already heads along
    the route; in the student's own endgame states it heads there far less often than its
    teacher does (MODEL_CARD, session 48), so a closed-loop scale above 1 is the knob."""

    shared_across_teams = True

    def __init__(
        self,
        world: Map,
        rng: np.random.Generator,
        checkpoint: str | Path = DEFAULT_CHECKPOINT,
        temperature: float = 1.0,
        argmax: bool = False,
        hold: float = 1.0,
        endgame_temperature: float | None = None,
        stature_hold: float = 1.0,
        move_hold: float = 1.0,
        prior_scale: float = 1.0,
    ):
        for name, value in (
            ("temperature", temperature),
            ("endgame_temperature", endgame_temperature),
            ("prior_scale", prior_scale),
        ):
            if value is not None and value <= 0:
                raise ValueError(f"{name} must be positive, got {value}")
        holds = {"hold": hold, "stature_hold": stature_hold, "move_hold": move_hold}
        for name, value in holds.items():
            if not value >= 1:
                raise ValueError(f"{name} must be at least 1 decision, got {value}")
        super().__init__(world, rng)
        endgame = None if endgame_temperature is None else float(endgame_temperature)
        self.model = _policy_model(str(checkpoint), float(temperature), endgame, float(prior_scale))
        self.argmax = argmax
        self.hold, self.stature_hold, self.move_hold = (float(h) for h in holds.values())
        self.reset()

    def reset(self) -> None:
        self.features = LiveFeatures(self.world)
        self._previous: np.ndarray | None = None  # last query's tokens (HISTORY models)
        self._stood = np.zeros(PLAYER_SLOTS, np.int64)  # decisions stood still in a row
        self.distribution = np.zeros((PLAYER_SLOTS, len(HORIZONS), N_CLASSES), np.float32)
        self._queried_at = -1
        self._quantile = self.rng.random(PLAYER_SLOTS)
        self._stature_quantile = self.rng.random(PLAYER_SLOTS)
        self._move_quantile = self.rng.random(PLAYER_SLOTS)

    def observe(self, obs: Observation) -> None:
        self.features.observe(obs)

    def model_distribution(self, slot: int) -> np.ndarray:
        return self.distribution[slot]

    @property
    def acting_horizon(self) -> int:
        return self.model.model.config.acting_horizon

    def query(self, view: TeamView) -> dict[str, np.ndarray]:
        obs = view.obs
        if self._queried_at != obs.tick:
            alive = obs.alive & obs.present
            self.distribution = self.model.query(self.tokens(obs), alive)
            self._queried_at = obs.tick
        out = {}
        for name in view.players:
            slot = view.slot(name)
            p = self.distribution[slot, self.acting_horizon]
            if self.argmax:
                out[name] = one_hot(int(np.argmax(p)))
            elif max(self.hold, self.stature_hold, self.move_hold) > 1:
                out[name] = one_hot(self._sample(slot, p))
            else:
                out[name] = p
        return out

    def _sample(self, slot: int, p: np.ndarray) -> int:
        """A class drawn from p by the player's held quantiles: whether it moves (move_hold),
        the class (hold; among the moving ones once move_hold decided), its stature
        (stature_hold)."""
        if self.move_hold > 1:
            if self._held(self._move_quantile, slot, self.move_hold) * p.sum() < p[STAND_STILL]:
                return STAND_STILL
            p = p.copy()
            p[STAND_STILL] = 0.0
        cls = class_at(np.cumsum(p, dtype=np.float64), self._held(self._quantile, slot, self.hold))
        options = statures_of(cls) if self.stature_hold > 1 else None
        if options is None:
            return cls
        held = self._held(self._stature_quantile, slot, self.stature_hold)
        return int(options[class_at(np.cumsum(p[options]), held)])

    def _held(self, quantiles: np.ndarray, slot: int, hold: float) -> float:
        """The player's quantile in `quantiles`, redrawn first with chance 1/hold."""
        if self.rng.random() < 1.0 / hold:
            quantiles[slot] = self.rng.random()
        return quantiles[slot]

    def prefill(self, tick: int, distribution: np.ndarray) -> None:
        """Take this tick's (10, 3, N_CLASSES) distribution from a query batched across games (call
        observe and tokens first); the decision at this tick then makes no query of its own."""
        self.distribution, self._queried_at = distribution, tick

    def tokens(self, obs: Observation) -> np.ndarray:
        """This tick's model input (with the previous query's tokens for HISTORY models)."""
        raw = self.features.raw(obs)
        tokens = expand(raw)
        config = self.model.model.config
        if not config.history:
            return tokens
        before, self._previous = self._previous, tokens
        stood = None
        if config.stood:
            stood = self._stood = stood_steps(self._stood, stood_still(tokens, before))
        way = route_inputs(self.world, raw) if config.route else None
        flags = None
        if config.state_flags:
            flags = state_flags(obs.walking, obs.crouching, obs.defusing)
        return with_history(tokens, before, config.motion, stood, config.lead, way, flags)
