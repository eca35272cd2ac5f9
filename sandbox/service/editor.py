"""Edits of a session's setup: where a player stands and looks, and the structural edits (add
or remove a player, the bombsite) that restart the round from the current state. Each checks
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


def edited_setup(
    world: Map, current: Scenario, living: list[str], bombsite, add_team, add_position, remove
) -> Scenario:
    """The current scenario with the edits made; living: the names of its players, in order."""
    setup = current.model_dump()
    if bombsite is not None:
        if bombsite not in SITE_NAMES:
            raise SessionError(f"bombsite must be A or B, got {bombsite!r}")
        setup["bombsite"], setup["bomb_position"] = bombsite, None
    if remove is not None:
        setup["players"] = [p for p, n in zip(setup["players"], living, strict=True) if n != remove]
    if add_team is not None:
        setup["players"].append(_new_player(world, setup, add_team, add_position))
    try:
        return Scenario.model_validate(setup)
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
