"""GameBot: a baseline in the spirit of the stock Counter-Strike bot. CTs take the shortest
path to the bomb; Ts pick a random hiding spot near it and hold; everyone stops when an enemy
is in view; no team coordination (no roles, spacing or shared plans)."""

from __future__ import annotations

import numpy as np

from model.movement import STAND_STILL, one_hot
from simulator.map import Map

from .routing import PathFollower, move_toward, was_moving
from .source import MovementSource
from .view import TeamView

HIDE_MIN, HIDE_MAX = 150.0, 700.0  # walking distance from the bomb of T hiding spots


class GameBot(MovementSource):
    def __init__(self, world: Map, rng: np.random.Generator):
        super().__init__(world, rng)
        self.reset()

    def reset(self) -> None:
        self.followers: dict[str, PathFollower] = {}
        self.spots: dict[str, np.ndarray] = {}

    def query(self, view: TeamView) -> dict[str, np.ndarray]:
        return {name: one_hot(self._move(view, name)) for name in view.players}

    def _move(self, view: TeamView, name: str) -> int:
        obs, slot = view.obs, view.slot(name)
        if not obs.alive[slot] or view.seen[slot].any():
            return STAND_STILL
        follower = self.followers.setdefault(name, PathFollower(self.world))
        follower.set_goal(obs.bomb_position if view.team == "CT" else self._spot(view, name))
        moving = was_moving(view, name)
        point = follower.next_point(obs.position[slot], obs.area[slot], moving)
        return move_toward(obs.position[slot], point, view.speed(name), moving)

    def _spot(self, view: TeamView, name: str) -> np.ndarray:
        """A random area that sees the bomb's area, at a walking distance of 150-700."""
        if name not in self.spots:
            world = self.world
            bomb = int(world.nearest_area(view.obs.bomb_position + [0, 0, 1])[0])
            dist = world.geodesic[:, bomb]
            ok = world.pvs[bomb] & (dist >= HIDE_MIN) & (dist <= HIDE_MAX) & ~world.stuck
            choices = np.flatnonzero(ok) if ok.any() else np.array([bomb])
            self.spots[name] = world.centres[self.rng.choice(choices)]
        return self.spots[name]
