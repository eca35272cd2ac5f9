"""RuleMove (SPEC.md §6): per-site routes, push/bait/lurk roles with spacing, A*, jumping."""

from __future__ import annotations

import numpy as np

from model.movement import STAND_STILL, one_hot
from simulator.map import Map

from .routing import PathFollower, move_toward, was_moving, waypoint_areas
from .source import MovementSource
from .view import TeamView

# offense: waypoint lists to the bomb; defense: (hold spots, chokepoints farther out)
OFFENSE_ROUTES = {
    "A": (
        ("LongDoors", "LongA", "ARamp", "BombsiteA"),
        ("CTSpawn", "UnderA", "ARamp", "BombsiteA"),
        ("ShortStairs", "ExtendedA", "BombsiteA"),
    ),
    "B": (
        ((9046, 9045, 9029, 9038), "BombsiteB"),
        ("Hole", "BombsiteB"),
        ((1229, 1230, 1226), "BombsiteB"),
    ),
}
DEFENSE_ROUTES = {
    "A": (
        (("ARamp", (1794, 1799), (4170,), (5211, 8286, 8287)), ((4170,), (3653,))),
        (("BombsiteA", "LongA"), ("UnderA", "CTSpawn")),
        (("BombsiteA", "ExtendedA"), ((4048,), "ShortStairs")),
    ),
    "B": (
        (((1642,), (1911,)), ("BDoors", "MidDoors")),
        (("BombsiteB", "Hole"), ("Hole", "MidDoors")),
        (((4010, 6813), "UpperTunnel"), ("UpperTunnel", "TunnelStairs")),
    ),
}
ROLES = ("push", "bait", "lurk")
BAIT_SPACING = 300.0  # a bait stays this much farther from the bomb than its pusher
LURK_GO = 1200.0  # a lurker moves once a pusher elsewhere is this close to the bomb


class RuleMove(MovementSource):
    """One instance per team. Roles and routes are chosen at the first query of a round."""

    def __init__(self, world: Map, rng: np.random.Generator):
        super().__init__(world, rng)
        self.reset()

    def reset(self) -> None:
        self.plan: dict[str, dict] = {}
        self.followers: dict[str, PathFollower] = {}

    def query(self, view: TeamView) -> dict[str, np.ndarray]:
        if not self.plan:
            self._assign(view)
        out = {}
        for name in view.players:
            if name in self.plan:
                out[name] = one_hot(self._move(view, name))
        return out

    # --- roles and routes -------------------------------------------------------------------
    def _assign(self, view: TeamView) -> None:
        obs, world = view.obs, self.world
        site = obs.bombsite
        alive = [n for n in view.players if obs.alive[view.slot(n)]]
        bomb_area = int(world.nearest_area(obs.bomb_position + [0, 0, 1])[0])
        to_bomb = {n: world.geodesic[obs.area[view.slot(n)], bomb_area] for n in alive}
        routes = OFFENSE_ROUTES[site] if view.team == "CT" else DEFENSE_ROUTES[site]
        groups: dict[int, list[str]] = {}
        for n in sorted(alive, key=lambda n: to_bomb[n]):
            area = obs.area[view.slot(n)]
            firsts = [waypoint_areas(world, self._first_areas(r, view.team)) for r in routes]
            r = int(np.argmin([world.geodesic[area, f].min() for f in firsts]))
            groups.setdefault(r, []).append(n)
        for r, names in groups.items():
            for k, n in enumerate(names):
                role = "push" if k == 0 else "bait"
                if k == 0 and len(groups) > 1 and self.rng.random() < 0.3:
                    role = "lurk"
                self.plan[n] = {"route": r, "role": role, "waypoint": 0}
        if self.plan and not any(p["role"] == "push" for p in self.plan.values()):
            first = min(self.plan, key=lambda n: to_bomb[n])
            self.plan[first]["role"] = "push"
        self.followers = {n: PathFollower(world) for n in self.plan}

    @staticmethod
    def _first_areas(route, team):
        return route[0] if team == "CT" else route[0][0]

    # --- moving -----------------------------------------------------------------------------
    def _move(self, view: TeamView, name: str) -> int:
        obs, slot, plan = view.obs, view.slot(name), self.plan[name]
        if not obs.alive[slot]:
            return STAND_STILL
        if plan["role"] != "push" and self._waits(view, name):
            return STAND_STILL
        point = self._next_point(view, name)
        if point is None and view.team == "CT" and self._advance(view, name):
            point = self._next_point(view, name)
        return move_toward(obs.position[slot], point, view.speed(name), was_moving(view, name))

    def _next_point(self, view: TeamView, name: str):
        slot, follower = view.slot(name), self.followers[name]
        follower.set_goal(self._target(view, name))
        return follower.next_point(
            view.obs.position[slot], view.obs.area[slot], was_moving(view, name)
        )

    def _advance(self, view: TeamView, name: str) -> bool:
        """Arrived at a waypoint's spot without entering its place: go on to the next."""
        plan = self.plan[name]
        if plan["waypoint"] >= len(OFFENSE_ROUTES[view.obs.bombsite][plan["route"]]) - 1:
            return False
        plan["waypoint"] += 1
        return True

    def _target(self, view: TeamView, name: str) -> np.ndarray:
        obs, slot, plan = view.obs, view.slot(name), self.plan[name]
        world = self.world
        if view.team == "CT":
            route = OFFENSE_ROUTES[obs.bombsite][plan["route"]]
            areas = waypoint_areas(world, route[plan["waypoint"]])
            if obs.area[slot] in areas and plan["waypoint"] < len(route) - 1:
                plan["waypoint"] += 1
                areas = waypoint_areas(world, route[plan["waypoint"]])
            if plan["waypoint"] == len(route) - 1:
                return obs.bomb_position
        else:
            holds, chokes = DEFENSE_ROUTES[obs.bombsite][plan["route"]]
            spot = chokes[0] if plan["role"] == "push" else holds[0]
            areas = waypoint_areas(world, spot)
        best = areas[np.argmin(world.geodesic[obs.area[slot], areas])]
        return world.centres[best]

    def _waits(self, view: TeamView, name: str) -> bool:
        """Bait: wait until the pusher on my route leads by BAIT_SPACING. Lurk: wait until a
        pusher on another route is near the bomb. Defenders hold without waiting."""
        if view.team != "CT":
            return False
        obs, world, me = view.obs, self.world, self.plan[name]
        bomb_area = int(world.nearest_area(obs.bomb_position + [0, 0, 1])[0])
        mine = world.walking_distance(obs.position[view.slot(name)], bomb_area)
        pushers = [
            (n, p) for n, p in self.plan.items() if p["role"] == "push" and obs.alive[view.slot(n)]
        ]
        if not pushers:
            me["role"] = "push"  # the pusher died: the passive players take over
            return False
        for n, p in pushers:
            theirs = world.walking_distance(obs.position[view.slot(n)], bomb_area)
            same_route = p["route"] == me["route"]
            if not np.isfinite(mine - theirs):
                continue  # one of us is off the walkable graph: no spacing to keep
            if me["role"] == "bait" and same_route and mine - theirs < BAIT_SPACING:
                return True
            if me["role"] == "lurk" and not same_route and theirs <= LURK_GO:
                return False
        return me["role"] == "lurk"
