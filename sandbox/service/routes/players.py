"""Players of a session and its setup: their movement source, where they stand, adding and
removing them, the bombsite and the round time (edits of the setup: the round starts again
from it), and edit mode."""

from __future__ import annotations

from fastapi import APIRouter

from .. import schemas as S
from ..deps import SessionOf
from ..responses import SessionState
from ..sources import source_names

router = APIRouter(tags=["players"])
PLAYER = "/api/sessions/{session_id}/players/{name}"


@router.get("/api/sources")
def list_sources() -> list[str]:
    """The movement sources a player can have (the agents' registry)."""
    return source_names()


@router.put(PLAYER + "/source")
def set_source(s: SessionOf, name: S.PlayerName, body: S.SetSource) -> SessionState:
    if body.source == "human":
        s.take_control(name)  # reverts within a second unless the control socket sends keys
    else:
        s.set_source(name, body.source)
    return s.state()


@router.put(PLAYER)
def move_player(s: SessionOf, name: S.PlayerName, body: S.MovePlayer) -> SessionState:
    s.move_player(name, body.position, body.yaw, body.pitch, body.health)
    return s.state()


@router.post("/api/sessions/{session_id}/players")
def add_player(s: SessionOf, body: S.AddPlayer) -> SessionState:
    s.edit_setup(add_team=body.team, add_position=body.position)
    return s.state()


@router.delete(PLAYER)
def remove_player(s: SessionOf, name: S.PlayerName) -> SessionState:
    s.edit_setup(remove=name)
    return s.state()


@router.put("/api/sessions/{session_id}/bombsite")
def set_bombsite(s: SessionOf, body: S.SetBombsite) -> SessionState:
    s.edit_setup(bombsite=body.bombsite)
    return s.state()


@router.put("/api/sessions/{session_id}/time_left")
def set_time_left(s: SessionOf, body: S.SetTimeLeft) -> SessionState:
    s.edit_setup(time_left=body.seconds)
    return s.state()


@router.put("/api/sessions/{session_id}/editing")
def set_editing(s: SessionOf, body: S.SetEditing) -> SessionState:
    s.set_editing(body.editing)
    return s.state()
