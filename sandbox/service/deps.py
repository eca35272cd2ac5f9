"""Shared lookups of the routes, as FastAPI dependencies: the service's parts from the app's
state, and the session a path names (404 when there is none)."""

from __future__ import annotations

from typing import Annotated

from fastapi import Depends, HTTPException
from starlette.requests import HTTPConnection

from .clips import ClipStore
from .config import ServiceConfig
from .manager import SessionManager
from .session import Session


def _manager(conn: HTTPConnection) -> SessionManager:
    return conn.app.state.manager


def _clips(conn: HTTPConnection) -> ClipStore:
    return conn.app.state.clips


def _config(conn: HTTPConnection) -> ServiceConfig:
    return conn.app.state.config


Manager = Annotated[SessionManager, Depends(_manager)]
Clips = Annotated[ClipStore, Depends(_clips)]
Config = Annotated[ServiceConfig, Depends(_config)]


def _session(session_id: str, manager: Manager) -> Session:
    try:
        return manager.get(session_id)
    except KeyError:
        raise HTTPException(
            404, f"no session {session_id!r} (ids come from POST /api/sessions)"
        ) from None


SessionOf = Annotated[Session, Depends(_session)]
