"""Edits of a session: where a player stands and looks (in the live round, or in the setup
while editing), and the edits of the setup itself (add or remove a player, the bombsite, the
round's time) after which the round starts again from the edited setup. Each checks
everything before anything changes and names what was wrong."""

from __future__ import annotations

import numpy as np

from simulator.api import Observation
from simulator.constants import MAX_PLAYERS_PER_TEAM, SITE_NAMES, SLOT_NAMES, TEAM_NAMES
from simulator.map import Map
from simulator.scenario import RetakesConfig, Scenario, nearest_valid_point, random_retake

from .errors import SessionError


def player_changes(world: Map, obs: Observation, name: str, position, yaw, pitch, health) -> dict:
    """Simulator.set_state changes for one player: a position is dropped onto the floor under
    it (z: given, else the player's own height)."""
    changes = {}
    if position is not None:
        p = np.asarray(position, dtype=float)
        if p.shape not in ((2,), (3,)) or not np.isfinite(p).all():
            raise SessionError(f"position must be 2 or 3 finite numbers, got {position}")
        z = p[2] if p.shape == (3,) else obs.position[SLOT_NAMES.index(name), 2]
        changes["position"] = world.drop_point(p[:2], z)
        changes["velocity"] = (0.0, 0.0, 0.0)
    for key, value in (("yaw", yaw), ("pitch", pitch), ("health", health)):
        if value is not None:
            changes[key] = value
    return changes


def setup_names(setup: Scenario) -> list[str]:
    """The players' names in a setup, in its order (CTs and Ts are numbered as they come)."""
    counts = {"CT": 0, "T": 0}
    names = []
    for p in setup.players:
        names.append(f"{p.team}{counts[p.team]}")
        counts[p.team] += 1
    return names


def edited_setup(
    world: Map, setup: Scenario, bombsite=None, add_team=None, add_position=None, remove=None,
    time_left=None, player=None,
) -> Scenario:  # fmt: skip
    """The setup with the edits made; player: (name, PlayerSpec fields to change)."""
    raw = setup.model_dump()
    names = setup_names(setup)
    if bombsite is not None:
        if bombsite not in SITE_NAMES:
            raise SessionError(f"bombsite must be A or B, got {bombsite!r}")
        raw["bombsite"], raw["bomb_position"] = bombsite, None
    if time_left is not None:
        raw["time_left"] = time_left
    if player is not None:
        name, changes = player
        raw["players"][names.index(name)].update(changes)
    if remove is not None:
        raw["players"] = [p for p, n in zip(raw["players"], names, strict=True) if n != remove]
    if add_team is not None:
        raw["players"].append(_new_player(world, raw, add_team, add_position))
    try:
        return Scenario.model_validate(raw)
    except ValueError as exc:
        raise SessionError(str(exc)) from exc


def _new_player(world: Map, setup: dict, team: str, position) -> dict:
    """A player of the team at the position (the nearest point of the mesh), or where the
    random mode would spawn one."""
    if team not in TEAM_NAMES:
        raise SessionError(f"team must be CT or T, got {team!r}")
    if sum(p["team"] == team for p in setup["players"]) >= MAX_PLAYERS_PER_TEAM:
        raise SessionError(f"{team} already has {MAX_PLAYERS_PER_TEAM} players")
    if position is None:
        spawn = random_retake(
            world,
            RetakesConfig(bombsite=setup["bombsite"]),
            np.random.default_rng(len(setup["players"])),
        )
        position = next(p.position for p in spawn.players if p.team == team)
    p = nearest_valid_point(world, np.asarray(position, dtype=float))
    return {"team": team, "position": tuple(p.tolist())}
