"""Teamwork (SPEC §7): rounds that reach flanking and spreading configurations, and rounds with
the two positioning mistakes. A team's situation at a tick is the multiset of its alive players'
places plus the bombsite, so everything is read from per-tick place counts."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from simulator.map import Map
from simulator.trace import Trace

from . import rounds
from .rounds import DEFENSE, OFFENSE


@dataclass(frozen=True)
class Configuration:
    name: str
    team: int
    site: str
    places: tuple[str, ...]  # a multiset: repeated names need that many players there


FLANKS = (
    Configuration("F1", OFFENSE, "A", ("ShortStairs", "LongA")),
    Configuration("F2", OFFENSE, "A", ("ShortStairs", "CTSpawn")),
    Configuration("F3", OFFENSE, "A", ("CTSpawn", "LongA")),
    Configuration("F4", OFFENSE, "B", ("BDoors", "UpperTunnel")),
    Configuration("F5", OFFENSE, "B", ("Hole", "UpperTunnel")),
)
SPREADS = (
    Configuration("S1", DEFENSE, "A", ("BombsiteA", "LongA", "ExtendedA")),
    Configuration("S2", DEFENSE, "A", ("BombsiteA", "BombsiteA", "LongA")),
    Configuration("S3", DEFENSE, "A", ("BombsiteA", "ARamp", "LongA")),
    Configuration("S4", DEFENSE, "B", ("BombsiteB", "BDoors", "UpperTunnel")),
    Configuration("S5", DEFENSE, "B", ("BombsiteB", "BombsiteB", "BDoors")),
    Configuration("S6", DEFENSE, "B", ("BombsiteB", "BombsiteB", "UpperTunnel")),
)


@dataclass(frozen=True)
class Mistake:
    """At a tick all alive defense players are in `defense`, an offense player is in
    `offense`, and at the next tick a defense player has stepped into `into`."""

    name: str
    site: str
    defense: tuple[str, ...]
    offense: tuple[str, ...]
    into: str


MISTAKES = (
    Mistake("A", "A", ("BombsiteA", "ExtendedA"), ("CTSpawn", "UnderA"), "UnderA"),
    Mistake("B", "B", ("BombsiteB", "UpperTunnel"), ("BDoors",), "BDoors"),
)


def place_counts(trace: Trace, world: Map) -> np.ndarray:
    """(T, 2, n_places) alive players of each team in each place at each tick."""
    place = rounds.places(trace, world)
    on = trace.alive & (place >= 0)
    onehot = (place[..., None] == np.arange(len(world.places))) & on[..., None]
    team = trace.teams
    return np.stack([onehot[:, team == t].sum(axis=1) for t in (OFFENSE, DEFENSE)], axis=1)


def _places(world: Map, names: Sequence[str]) -> np.ndarray:
    return np.array([world.places.index(n) for n in names])


def configuration_rounds(
    traces: Sequence[Trace], world: Map, configurations: Sequence[Configuration]
) -> np.ndarray:
    """(n_configurations,) rounds with at least one tick in each configuration."""
    wanted = [
        np.bincount(_places(world, c.places), minlength=len(world.places)) for c in configurations
    ]
    out = np.zeros(len(configurations), dtype=np.int64)
    for trace in traces:
        counts = place_counts(trace, world)
        team_alive = rounds.team_alive(trace)
        site = trace.start.bombsite
        for i, c in enumerate(configurations):
            if c.site != site:
                continue
            players = team_alive[:, c.team] == len(c.places)
            out[i] += (players & (counts[:, c.team] == wanted[i]).all(axis=1)).any()
    return out


def mistake_rounds(traces: Sequence[Trace], world: Map) -> np.ndarray:
    """(len(MISTAKES),) rounds with at least one occurrence of each mistake."""
    out = np.zeros(len(MISTAKES), dtype=np.int64)
    for trace in traces:
        counts = place_counts(trace, world)
        defense_alive = rounds.team_alive(trace)[:, DEFENSE]
        site = trace.start.bombsite
        for i, m in enumerate(MISTAKES):
            if m.site != site:
                continue
            held = counts[:, DEFENSE, _places(world, m.defense)].sum(axis=1)
            setup = (defense_alive > 0) & (held == defense_alive)
            setup &= counts[:, OFFENSE, _places(world, m.offense)].sum(axis=1) > 0
            stepped = counts[1:, DEFENSE, world.places.index(m.into)] > 0
            out[i] += (setup[:-1] & stepped).any()
    return out
