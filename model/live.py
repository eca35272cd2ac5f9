"""Live player tokens: the features of SPEC.md §5 for a running game, computed the way
curation computes them from a trace (same functions, same sample rate), so a model sees in
play what it saw in training.

observe() every tick the agents run (it reads the shot and hurt events); tokens() at each
16 Hz decision (it also updates the visibility timers, which curation samples at 16 Hz).
"""

from __future__ import annotations

import numpy as np

from simulator.api import Observation
from simulator.constants import EYE_CROUCHED, EYE_STANDING, PLAYER_SLOTS, SLOT_NAMES, TICK_RATE
from simulator.map import Map
from simulator.sight import enemy_visibility

from . import features as F

_SLOT = {name: i for i, name in enumerate(SLOT_NAMES)}


class LiveFeatures:
    """Per-game timers since each player last shot, was hurt, saw an enemy (with and without
    field of view) and might have been seen."""

    def __init__(self, world: Map):
        self.world = world
        self.last = np.full((PLAYER_SLOTS, len(F.SINCE_NAMES)), -np.inf)

    def observe(self, obs: Observation) -> None:
        """Events count from the tick they are known at (features.known_at, as in curation)."""
        for e in obs.events:
            if e.kind == "shoot":
                self.last[_SLOT[e.source], 0] = F.known_at(e.tick) / TICK_RATE
            elif e.kind == "hurt" and e.target is not None:
                self.last[_SLOT[e.target], 1] = F.known_at(e.tick) / TICK_RATE

    def raw(self, obs: Observation, strategy: int = 1) -> np.ndarray:
        """(10, N_RAW) float32 compact tokens of this tick (features.expand makes the model's)."""
        now = obs.tick / TICK_RATE
        alive = obs.alive & obs.present
        is_t = obs.is_t
        los, fov = enemy_visibility(
            self.world,
            obs.position[None],
            obs.crouching[None],
            obs.yaw[None],
            alive[None],
            is_t[None],
        )
        los, fov = los[0], fov[0]
        for k, flags in ((2, los), (3, los & fov), (4, los & fov.T)):
            self.last[flags.any(axis=1), k] = now
        eye = np.where(obs.crouching, EYE_CROUCHED, EYE_STANDING)
        crosshair = F.crosshair_angles(
            obs.position[None], eye[None], obs.yaw[None], obs.pitch[None], alive[None], is_t[None]
        )
        site = {"A": 0, "B": 1}.get(obs.bombsite, 2)
        elapsed = F.ROUND_TIME - obs.seconds_to_explosion
        return F.raw_tokens(
            obs.position[None],
            alive[None],
            is_t[None],
            np.array([site]),
            np.array([elapsed]),
            crosshair,
            (now - self.last)[None],
            np.array([strategy]),
            obs.bomb_position[None],
        )[0]
