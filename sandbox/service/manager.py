"""The sessions of one service: created with unguessable ids, capped in number."""

from __future__ import annotations

import gc
import secrets
import threading
import time

from simulator.map import Map

from .errors import SessionError
from .session import Session


class SessionLimitError(SessionError):
    """Too many sessions; the message says how many are allowed."""


class SessionManager:
    """idle_timeout: a session nobody has asked about for this long (s) is closed when a new
    one needs its place (the page polls its session twice a second while open)."""

    def __init__(self, world: Map, max_sessions: int = 4, idle_timeout: float = 600.0):
        self.world, self.max_sessions, self.idle_timeout = world, max_sessions, idle_timeout
        self._sessions: dict[str, Session] = {}
        self._seen: dict[str, float] = {}
        self._lock = threading.Lock()

    def create(self, start, **options) -> Session:
        self._close_idle()
        with self._lock:
            if len(self._sessions) >= self.max_sessions:
                raise SessionLimitError(
                    f"at most {self.max_sessions} sessions may run at once; delete one first"
                )
            session_id = secrets.token_urlsafe(16)
            session = Session(session_id, self.world, start, **options)
            self._sessions[session_id] = session
            self._seen[session_id] = time.monotonic()
        # Long-lived objects (map, model, scene) leave the collector's view: full collections
        # over them paused game loops for up to 100 ms, now they scan only what is new.
        gc.freeze()
        return session

    def get(self, session_id: str) -> Session:
        session = self._sessions.get(session_id)
        if session is None:
            raise KeyError(session_id)
        self._seen[session_id] = time.monotonic()
        return session

    def _close_idle(self) -> None:
        now = time.monotonic()
        for session_id, seen in list(self._seen.items()):
            if now - seen > self.idle_timeout and session_id in self._sessions:
                self.delete(session_id)

    def known(self, ids: list[str]) -> list[Session]:
        return [self._sessions[i] for i in ids if i in self._sessions]

    def delete(self, session_id: str) -> None:
        with self._lock:
            session = self._sessions.pop(session_id, None)
            self._seen.pop(session_id, None)
        if session is None:
            raise KeyError(session_id)
        session.close()

    def close(self) -> None:
        for session_id in list(self._sessions):
            self.delete(session_id)
