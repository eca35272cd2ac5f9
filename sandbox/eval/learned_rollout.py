"""The learned model as a trajectory.Policy, for minJADE / minJFDE (Table 7.6).

SPEC §7: rollouts move the players, every other input comes from the log. So a step's
tokens are the log's curated tokens at that tick (curation's own feature code, as in
training) with the positions replaced by each rollout's. Curation keeps only the stretch
where a CT is alive; past it a step reuses the last curated sample's features (only
positions change).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from model import features as F
from model.data.curate import Samples, curate
from model.infer import FastPolicyModel
from model.movement import N_CLASSES, STAND_STILL
from model.route import route_inputs
from simulator.constants import PLAYER_SLOTS
from simulator.map import Map

from .trajectory import LoggedRound, RolloutState


class LearnedRollout:
    """The k rollouts are one query with a batch of k games (FastPolicyModel.query_many), over
    the players alive in the log at that step."""

    def __init__(self, world: Map, checkpoint: Path, temperature: float = 1.0):
        from model.train import load_model

        self.world = world
        self.model = FastPolicyModel(load_model(Path(checkpoint)), temperature)
        self._cached: tuple[LoggedRound, Samples] | None = None
        self._previous: tuple | None = None  # (window step, tokens, decisions stood still)

    def _samples(self, logged: LoggedRound) -> Samples:
        if self._cached is None or self._cached[0] is not logged:
            self._cached = (logged, curate(logged.trace, self.world))
        return self._cached[1]

    def __call__(self, state: RolloutState) -> np.ndarray:
        samples = self._samples(state.round)
        k = len(state.positions)
        at = np.searchsorted(samples.tick, state.tick, side="right") - 1
        out = np.zeros((k, PLAYER_SLOTS, N_CLASSES))
        if at < 0:  # no curated sample yet (a team empty from the start): stand still
            out[..., STAND_STILL] = 1.0
            return out
        raw = np.repeat(samples.raw[at][None], k, axis=0)
        raw[..., :3] = state.positions
        alive = np.broadcast_to(state.alive, (k, PLAYER_SLOTS))
        horizon = self.model.model.config.acting_horizon
        tokens = self._tokens(state, raw, samples.flags[at])
        out[:] = self.model.query_many(tokens, alive)[:, :, horizon]
        return out

    def _tokens(self, state: RolloutState, raw: np.ndarray, flags: np.ndarray) -> np.ndarray:
        """HISTORY models get the previous step's tokens beside the current ones (the current
        twice at a window's first step), as the live agent pairs its queries; the time stood
        still counts from a window's first step. flags: (10, len(STATE_FLAGS)) the logged
        state flags of the step, which a state-flag model reads as it reads the logged round's
        other features."""
        tokens = F.expand(raw)
        config = self.model.model.config
        if not config.history:
            return tokens
        key = (id(state.round), state.start, state.step)
        previous = self._previous
        follows = previous and previous[0] == (*key[:2], key[2] - 1)
        before, count = (previous[1], previous[2]) if follows else (None, 0)
        count = F.stood_steps(count, F.stood_still(tokens, before)) if config.stood else None
        self._previous = (key, tokens, count)
        way = route_inputs(self.world, raw) if config.route else None
        if config.state_flags:  # the same logged flags for each of the k rollouts
            flags = np.broadcast_to(flags, (*raw.shape[:-1], flags.shape[-1]))
        else:
            flags = None
        return F.with_history(tokens, before, config.motion, count, config.lead, way, flags)
