"""A session's live state in the shapes it is read in: the API's SessionState (everything the
page shows, from one read under the session's lock) and a scenario file of where everyone
stands now."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from model.movement import describe
from simulator.api import Observation
from simulator.map import Map
from simulator.scenario import (
    PlayerSpec,
    Scenario,
    ScenarioError,
    nearest_valid_point,
    snap_to_mesh,
)

from .errors import SessionError
from .responses import PlayerState, SessionState, TimelineState, ViewState
from .timeline import SNAP_EVERY

if TYPE_CHECKING:
    from .session import Session


def session_state(session: Session) -> SessionState:
    obs, result = session.sim.peek(), session.sim.result
    return SessionState(
        id=session.id,
        round=session.round,
        tick=obs.tick,
        seconds_to_explosion=obs.seconds_to_explosion,
        bombsite=obs.bombsite,
        bomb_position=obs.bomb_position.round(2).tolist(),
        players=[_player(session, obs, n, src) for n, src in session.sources.items()],
        result=None if result is None else result.__dict__,
        kills=list(session.kills),
        timeline=TimelineState(first=session.timeline.first, last=obs.tick, every=SNAP_EVERY),
        view=ViewState(**session.view.as_dict()),
        speed=session.clock.speed,
        paused=session.clock.paused,
        recording=session.recorder.active,
        worst_tick_lag_ms=session.clock.worst_lag_ms,
        random_mode=session.random_mode is not None,
        editing=session.editing,
        setup_time_left=session.scenario.time_left,
        error=session.loop.error,
    )


def _player(session: Session, obs: Observation, name: str, source: str) -> PlayerState:
    s = obs.slot(name)
    intent = "" if source == "human" else describe(session.agents.movement_class(name))
    return PlayerState(
        name=name,
        team=obs.team[s],
        source=source,
        alive=bool(obs.alive[s]),
        health=float(obs.health[s]),
        armor=float(obs.armor[s]),
        helmet=bool(obs.helmet[s]),
        defuse_kit=bool(obs.defuse_kit[s]),
        weapon=obs.weapon[s],
        ammo=int(obs.ammo[s]),
        position=obs.position[s].round(2).tolist(),
        yaw=float(obs.yaw[s]),
        pitch=float(obs.pitch[s]),
        place=session.world.place_of(obs.area[s])[0],
        intent=intent if obs.alive[s] else "",
    )


def wiped_out(obs: Observation) -> str | None:
    """The team with nobody left alive, if one is (the round is then over for good)."""
    living = obs.present & obs.alive
    for team, members in (("CT", ~obs.is_t), ("T", obs.is_t)):
        if not (living & members).any():
            return team
    return None


def live_scenario(obs: Observation, world: Map) -> Scenario:
    """The living players where they stand now, as a scenario that loads again: a player
    whose body overhangs the mesh's edge (as bodies may, by half their width) or who is in the
    air is put at the nearest point of the floor."""
    if (team := wiped_out(obs)) is not None:
        raise SessionError(
            f"no {team} is alive, so the live state is not a round that can start; "
            "restart the round first (POST .../reset)"
        )
    players = [
        PlayerSpec(
            team=obs.team[s],
            position=tuple(_on_floor(world, obs.position[s]).tolist()),
            yaw=float((obs.yaw[s] + 180.0) % 360.0 - 180.0),
            pitch=float(np.clip(obs.pitch[s], -89.0, 89.0)),
            health=max(int(round(obs.health[s])), 1),
            armor=int(round(obs.armor[s])),
            helmet=bool(obs.helmet[s]),
            defuse_kit=bool(obs.defuse_kit[s]),
            weapon=obs.weapon[s],
            crouching=bool(obs.crouching[s]),
        )
        for s in range(len(obs.names))
        if obs.present[s] and obs.alive[s]
    ]
    return Scenario(
        bombsite=obs.bombsite,
        bomb_position=tuple(obs.bomb_position.tolist()),
        time_left=max(obs.seconds_to_explosion, 1.0),
        players=players,
    )


def _on_floor(world: Map, point: np.ndarray) -> np.ndarray:
    try:
        return snap_to_mesh(world, "position", point)
    except ScenarioError:
        return nearest_valid_point(world, point)
