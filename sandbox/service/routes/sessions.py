"""Sessions: create, find, delete, and their clock."""

from __future__ import annotations

from pathlib import Path

from fastapi import APIRouter, Query

from simulator.scenario import RetakesConfig, Scenario, parse_scenario

from .. import schemas as S
from ..deps import Clips, Config, Manager, SessionOf
from ..errors import SessionError
from ..manager import SessionManager
from ..responses import CreatedSession, SessionState
from ..scenarios import startable_scenarios

router = APIRouter(prefix="/api/sessions", tags=["sessions"])


@router.post("", status_code=201)
def create_session(
    body: S.CreateSession, manager: Manager, clips: Clips, config: Config
) -> CreatedSession:
    s = manager.create(
        _start(body, manager, config.scenarios_dir),
        sources=dict(body.sources),
        default_source=body.default_source,
        seed=body.seed,
        auto_restart=body.auto_restart,
        paused=body.paused,
        clips=clips,
    )
    return CreatedSession(**s.state().model_dump(), viewer=f"/viewer/{s.id}/")


@router.get("")
def list_sessions(
    manager: Manager, ids: str = Query("", description="comma-separated ids you hold")
) -> list[SessionState]:
    """The states of those of the given sessions that exist (ids are never listed)."""
    return [s.state() for s in manager.known([i for i in ids.split(",") if i])]


@router.get("/{session_id}")
def get_session(s: SessionOf) -> SessionState:
    return s.state()


@router.delete("/{session_id}", status_code=204)
def delete_session(s: SessionOf, manager: Manager) -> None:
    manager.delete(s.id)


@router.put("/{session_id}/clock")
def set_clock(s: SessionOf, body: S.SetClock) -> SessionState:
    s.set_clock(body.speed, body.paused)
    return s.state()


@router.put("/{session_id}/view")
def set_view(s: SessionOf, body: S.SetView) -> SessionState:
    s.set_view(**body.model_dump())
    return s.state()


@router.post("/{session_id}/zoom", status_code=204)
def zoom(s: SessionOf, body: S.Zoom) -> None:
    s.zoom(body.x, body.y, body.factor)


@router.post("/{session_id}/step")
def step(s: SessionOf, body: S.Step) -> SessionState:
    s.step(body.ticks)
    return s.state()


@router.post("/{session_id}/rewind")
def rewind(s: SessionOf, body: S.Rewind) -> SessionState:
    """Back to a moment of this round (every half second), paused, to play on from there."""
    s.rewind(body.tick, reseed=body.reseed)
    return s.state()


@router.post("/{session_id}/reset")
def reset(s: SessionOf, body: S.Restart) -> SessionState:
    s.restart(new_random=body.new_random)
    return s.state()


def _start(body: S.CreateSession, manager: SessionManager, saved: Path) -> Scenario | RetakesConfig:
    if body.scenario:
        files = startable_scenarios(saved)
        if body.scenario not in files:
            raise SessionError(
                f"unknown scenario {body.scenario!r}; available: {', '.join(sorted(files))}"
            )
        return parse_scenario(files[body.scenario])
    if body.setup:
        return parse_scenario(body.setup)
    if body.from_session:
        try:
            return manager.get(body.from_session).current_scenario()
        except KeyError:
            raise SessionError(f"no session {body.from_session!r}") from None
    random = body.random or S.RandomMode()
    return RetakesConfig(**random.model_dump())
