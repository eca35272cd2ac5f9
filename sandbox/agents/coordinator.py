"""The team coordinator (SPEC.md §6): communication of sightings, each enemy's possible areas,
and the ranking and assignment of danger areas."""

from __future__ import annotations

import functools
from dataclasses import dataclass, field

import numpy as np
from scipy import sparse

from simulator.api import Observation
from simulator.map import Map
from simulator.spawns import SPAWNS

from ._areas import grow_possible, nearest_from, touching

ENEMY_SPEED = 250.0  # u/s: how fast an unseen enemy's possible areas grow
COVERED_RANGE = 750.0  # visible areas this close to a teammate count as checked
CHECK_MEMORY = 5.0  # s: a danger area looked at this recently ranks after unchecked ones
REASSIGN_AFTER = 1.0  # s: a player's danger area changes at most this often
DANGER_EVERY = 0.25  # s: danger ranking reruns this often (assignments hold a second anyway)


@dataclass
class Sighting:
    position: np.ndarray
    area: int
    time: float
    by: int  # slot of the teammate who saw it


@dataclass
class TeamState:
    """What the viewer and tests read: per enemy slot its possible areas; per player slot its
    danger area (-1 none)."""

    possible: dict[int, np.ndarray] = field(default_factory=dict)  # enemy slot -> area indices
    danger: dict[int, int] = field(default_factory=dict)
    sightings: dict[int, Sighting] = field(default_factory=dict)


@dataclass(frozen=True)
class _WalkEdges:
    src: np.ndarray  # directed walking edges src -> dst
    dst: np.ndarray
    hop_time: np.ndarray  # s an enemy takes along each edge
    indptr: np.ndarray  # the symmetric adjacency as CSR rows
    indices: np.ndarray


@functools.lru_cache(maxsize=4)
def _walk_edges(world: Map) -> _WalkEdges:
    """Per map, not per coordinator: two coordinators start every round."""
    g = world.graph.tocoo()
    adjacency = sparse.csr_array(world.adjacency)
    return _WalkEdges(
        g.row.astype(np.int64),
        g.col.astype(np.int64),
        np.asarray(g.data / ENEMY_SPEED, dtype=np.float64),
        adjacency.indptr.astype(np.int64),
        adjacency.indices.astype(np.int64),
    )


def planar_distances(xy: np.ndarray, points: np.ndarray) -> np.ndarray:
    """(len(points), len(xy)) planar distances."""
    dx = xy[None, :, 0] - points[:, None, 0]
    dy = xy[None, :, 1] - points[:, None, 1]
    return np.sqrt(dx * dx + dy * dy)


class TeamCoordinator:
    def __init__(self, world: Map, team: str, obs: Observation):
        self.world, self.team = world, team
        self.slots = [i for i, t in enumerate(obs.team) if t == team]
        self.enemies = [i for i, t in enumerate(obs.team) if t and t != team]
        self._slot_array = np.array(self.slots, dtype=np.int64)
        self.edges = _walk_edges(world)  # per map, shared (frozen copies too)
        n = world.n_areas
        start = np.zeros(n, dtype=bool)
        enemy_team = "T" if team == "CT" else "CT"
        start[world.index_of(SPAWNS[obs.bombsite][enemy_team])] = True
        if enemy_team == "T":
            start[world.bombsite_areas(obs.bombsite)] = True
        self.possible = np.tile(start, (len(obs.names), 1))
        self.arrival = np.zeros((len(obs.names), n))
        self.sightings: dict[int, Sighting] = {}
        self.danger: dict[int, int] = {}
        self._assigned_at: dict[int, float] = {}
        self.checked = np.full(n, -np.inf)
        self.visible = np.zeros(n, dtype=bool)
        self.in_view: set[int] = set()  # enemies a teammate saw at the last update
        self._danger_at = -np.inf

    # --- communication ----------------------------------------------------------------------
    def hear(self, obs: Observation, seen: np.ndarray, now: float) -> None:
        """Record every enemy a teammate sees this tick (shared with the whole team)."""
        watchers = seen[self._slot_array]  # (mates, 10)
        if not watchers.any():
            return
        watchers &= obs.alive[self._slot_array, None]
        first = watchers.argmax(axis=0).tolist()  # the first teammate who sees each enemy
        for e in np.flatnonzero(watchers.any(axis=0) & obs.alive).tolist():
            by = self.slots[first[e]]
            self.sightings[e] = Sighting(obs.position[e].copy(), int(obs.area[e]), now, by)

    # --- possible areas ---------------------------------------------------------------------
    def update(self, obs: Observation, seen: np.ndarray, now: float) -> None:
        """Grow, prune and collapse every enemy's possible areas; then assign danger areas."""
        mates = [s for s in self.slots if obs.alive[s] and obs.area[s] >= 0]
        areas = obs.area[mates]
        visible = self.world.pvs[areas].any(axis=0) if mates else np.zeros(self.world.n_areas, bool)
        visible[areas] = True
        visible |= self.world.adjacency[areas].any(axis=0) if mates else False
        self.visible = visible
        self.in_view = {e for e in self.enemies if obs.alive[e] and seen[mates, e].any()}
        unseen = []
        for e in self.enemies:
            if not obs.alive[e]:
                self.possible[e] = False
            elif e in self.in_view and obs.area[e] >= 0:
                self.possible[e] = False
                self.possible[e, obs.area[e]] = True
                self.arrival[e, obs.area[e]] = now
            else:
                unseen.append(e)
        if unseen:
            self._grow(np.array(unseen), now, visible)
        if now - self._danger_at >= DANGER_EVERY:
            self._assign_danger(obs, mates, now)
            self._danger_at = now

    def _grow(self, enemies: np.ndarray, now: float, visible: np.ndarray) -> None:
        """Spread each enemy's possible areas along nav edges it could have walked by now, drop
        what the team sees, and re-seed a set left empty."""
        before = self.possible[enemies]
        e = self.edges
        grow_possible(self.possible, self.arrival, enemies, e.src, e.dst, e.hop_time, visible, now)
        for k, enemy in enumerate(enemies):
            if not self.possible[enemy].any():
                self._reseed(self.possible[enemy], self.arrival[enemy], before[k], visible, now)

    def _reseed(self, possible, arrival, before, visible, now) -> None:
        """Everything was seen: the enemy slipped out of sight, so it is in the nearest unseen
        areas around where it could have been."""
        reached = before
        while not possible.any() and reached.any():
            grown = reached | self.world.adjacency[reached].any(axis=0)
            if (grown == reached).all():
                break
            reached = grown
            possible |= reached & ~visible
            arrival[possible] = now

    # --- danger areas -----------------------------------------------------------------------
    def _assign_danger(self, obs: Observation, mates: list[int], now: float) -> None:
        world = self.world
        if not mates:
            self.danger = {}
            return
        seen_by = world.pvs[obs.area[mates]]  # (mates, n)
        pos = obs.position[mates, :2]
        near = planar_distances(world.centres[:, :2], pos)  # (mates, n)
        # visible areas near a teammate count as checked: someone has them in view
        self.checked[(seen_by & (near <= COVERED_RANGE)).any(axis=0)] = now
        touches_hidden = touching(self.edges.indptr, self.edges.indices, ~self.visible)
        union = np.flatnonzero(self.possible_anywhere())
        offered = touches_hidden & seen_by.any(axis=0)
        # how soon an enemy could reach each offered area: from its nearest possible area
        reach_all = np.zeros(world.n_areas, dtype=np.float32)
        if len(union):
            cols = np.flatnonzero(offered)
            reach_all[cols] = nearest_from(world.geodesic, union, cols) / ENEMY_SPEED
        taken: set[int] = set()
        for k, s in enumerate(mates):
            keep = self.danger.get(s, -1)
            if keep >= 0 and now - self._assigned_at.get(s, -np.inf) < REASSIGN_AFTER:
                taken.add(keep)
                continue
            free = seen_by[k] & touches_hidden
            free[list(taken)] = False
            cand = np.flatnonzero(free)
            if len(cand) == 0:
                self.danger[s] = -1
                continue
            reach = reach_all[cand]
            recent = now - self.checked[cand] < CHECK_MEMORY
            best = cand[np.lexsort((near[k, cand], recent, reach))[0]]
            if best != keep:
                self._assigned_at[s] = now
            self.danger[s] = int(best)
            taken.add(int(best))

    def possible_anywhere(self) -> np.ndarray:
        """(n,) bool: the areas where some enemy may be."""
        return self.possible[self.enemies].any(axis=0)

    def mark_checked(self, area: int, now: float) -> None:
        self.checked[area] = now

    # --- for the viewer ---------------------------------------------------------------------
    def state(self) -> TeamState:
        return TeamState(
            possible={e: np.flatnonzero(self.possible[e]) for e in self.enemies},
            danger=dict(self.danger),
            sightings=dict(self.sightings),
        )
