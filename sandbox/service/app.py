"""The sandbox service: the JSON API (OpenAPI at /docs), the page (web/), each session's viser
viewer behind the same port (/viewer/<id>/, websocket proxied to the session's own viser
server on loopback) and the control websocket for playing as a player."""

from __future__ import annotations

import asyncio
import json
from contextlib import asynccontextmanager
from dataclasses import dataclass
from pathlib import Path

from fastapi import FastAPI, HTTPException, Query, WebSocket, WebSocketDisconnect
from fastapi.responses import FileResponse, HTMLResponse, JSONResponse
from fastapi.staticfiles import StaticFiles
from pydantic import BaseModel
from starlette.exceptions import HTTPException as StarletteHTTPException
from starlette.routing import Match

from simulator.files import atomic_write
from simulator.map import load_map
from simulator.scenario import (
    RetakesConfig,
    Scenario,
    ScenarioError,
    bundled_scenarios,
    parse_scenario,
)

from . import schemas as S
from .clips import VISER_CLIENT, ClipError, ClipStore
from .errors import SessionError
from .human_input import InputError
from .manager import SessionLimitError, SessionManager
from .proxy import proxy_websocket
from .session import Session

WEB_DIR = Path(__file__).resolve().parents[2] / "web"
SCENARIO_DIR = Path(__file__).resolve().parents[2] / "scenarios"


class ErrorBody(BaseModel):
    detail: str


ERROR_RESPONSES = {
    400: {"model": ErrorBody, "description": "the request cannot be carried out (says why)"},
    404: {"model": ErrorBody, "description": "no such session or clip"},
    409: {"model": ErrorBody, "description": "a scenario of that name exists"},
    429: {"model": ErrorBody, "description": "too many sessions"},
}


@dataclass(frozen=True)
class ServiceConfig:
    clips_dir: Path = Path("clips")
    scenarios_dir: Path = SCENARIO_DIR  # where "save as scenario" writes
    max_sessions: int = 4
    max_clips: int = 100


def create_app(config: ServiceConfig | None = None) -> FastAPI:
    config = config or ServiceConfig()
    world = load_map()
    manager = SessionManager(world, config.max_sessions)
    clips = ClipStore(config.clips_dir, config.max_clips)

    @asynccontextmanager
    async def lifespan(_app):
        yield
        manager.close()

    app = FastAPI(
        responses=ERROR_RESPONSES,
        title="MLMove sandbox",
        version="1",
        description="Watch, edit, play with and record retakes rounds of MLMove and baselines.",
        lifespan=lifespan,
    )
    app.state.manager, app.state.clips = manager, clips

    @app.exception_handler(SessionError)
    async def _session_error(_request, exc: SessionError):
        status = 429 if isinstance(exc, SessionLimitError) else 400
        return JSONResponse({"detail": str(exc)}, status_code=status)

    @app.exception_handler(StarletteHTTPException)
    async def _http_error(request, exc: StarletteHTTPException):
        headers = dict(exc.headers or {})
        if exc.status_code == 405:  # Allow: every method any route of this path takes
            headers["Allow"] = ", ".join(_methods_for(app, request.scope))
        return JSONResponse({"detail": exc.detail}, status_code=exc.status_code, headers=headers)

    @app.exception_handler(ScenarioError)
    async def _scenario_error(_request, exc: ScenarioError):
        return JSONResponse({"detail": str(exc)}, status_code=400)

    def session(session_id: str) -> Session:
        try:
            return manager.get(session_id)
        except KeyError:
            raise HTTPException(
                404, f"no session {session_id!r} (ids come from POST /api/sessions)"
            ) from None

    # --- sessions --------------------------------------------------------------------------
    @app.post("/api/sessions", status_code=201, tags=["sessions"])
    def create_session(body: S.CreateSession) -> dict:
        s = manager.create(
            _start(body, manager),
            controllers=dict(body.controllers),
            default_controller=body.default_controller,
            seed=body.seed,
            auto_restart=body.auto_restart,
            clips=clips,
        )
        return {**s.state(), "viewer": f"/viewer/{s.id}/"}

    @app.get("/api/sessions", tags=["sessions"])
    def list_sessions(ids: str = Query("", description="comma-separated ids you hold")) -> list:
        """The states of those of the given sessions that exist (ids are never listed)."""
        return [s.state() for s in manager.known([i for i in ids.split(",") if i])]

    @app.get("/api/sessions/{session_id}", tags=["sessions"])
    def get_session(session_id: str) -> dict:
        return session(session_id).state()

    @app.delete("/api/sessions/{session_id}", status_code=204, tags=["sessions"])
    def delete_session(session_id: str) -> None:
        session(session_id)
        manager.delete(session_id)

    @app.put("/api/sessions/{session_id}/clock", tags=["sessions"])
    def set_clock(session_id: str, body: S.SetClock) -> dict:
        s = session(session_id)
        s.set_clock(body.speed, body.paused)
        return s.state()

    @app.post("/api/sessions/{session_id}/step", tags=["sessions"])
    def step(session_id: str, body: S.Step) -> dict:
        s = session(session_id)
        s.step(body.ticks)
        return s.state()

    @app.post("/api/sessions/{session_id}/reset", tags=["sessions"])
    def reset(session_id: str, body: S.Restart) -> dict:
        s = session(session_id)
        s.restart(new_random=body.new_random)
        return s.state()

    # --- players and setup -----------------------------------------------------------------
    @app.put("/api/sessions/{session_id}/players/{name}/controller", tags=["players"])
    def set_controller(session_id: str, name: S.PlayerName, body: S.SetController) -> dict:
        s = session(session_id)
        if body.controller == "human":
            s.take_control(name)  # reverts within a second unless the control socket sends keys
        else:
            s.set_controller(name, body.controller)
        return s.state()

    @app.put("/api/sessions/{session_id}/players/{name}", tags=["players"])
    def move_player(session_id: str, name: S.PlayerName, body: S.MovePlayer) -> dict:
        s = session(session_id)
        s.move_player(name, body.position, body.yaw, body.pitch, body.health)
        return s.state()

    @app.post("/api/sessions/{session_id}/players", tags=["players"])
    def add_player(session_id: str, body: S.AddPlayer) -> dict:
        s = session(session_id)
        s.edit_setup(add_team=body.team, add_position=body.position)
        return s.state()

    @app.delete("/api/sessions/{session_id}/players/{name}", tags=["players"])
    def remove_player(session_id: str, name: S.PlayerName) -> dict:
        s = session(session_id)
        s.edit_setup(remove=name)
        return s.state()

    @app.put("/api/sessions/{session_id}/bombsite", tags=["players"])
    def set_bombsite(session_id: str, body: S.SetBombsite) -> dict:
        s = session(session_id)
        s.edit_setup(bombsite=body.bombsite)
        return s.state()

    @app.get("/api/sessions/{session_id}/scenario", tags=["scenarios"])
    def download_scenario(session_id: str) -> JSONResponse:
        scenario = session(session_id).current_scenario().model_dump(mode="json")
        headers = {"Content-Disposition": 'attachment; filename="scenario.json"'}
        return JSONResponse(scenario, headers=headers)

    @app.post("/api/sessions/{session_id}/scenario", status_code=201, tags=["scenarios"])
    def save_scenario(session_id: str, body: S.SaveScenario) -> dict:
        scenario = session(session_id).current_scenario()
        path = config.scenarios_dir / f"{body.name}.json"
        if path.exists() and not body.overwrite:
            raise HTTPException(
                409, f"scenario {body.name!r} exists; pass overwrite=true to replace it"
            )
        _write_json(path, scenario.model_dump(mode="json"))
        return {"name": body.name, "path": str(path)}

    @app.get("/api/scenarios", tags=["scenarios"])
    def list_scenarios() -> list[str]:
        return sorted(bundled_scenarios())

    # --- clips -----------------------------------------------------------------------------
    @app.post("/api/sessions/{session_id}/recording", status_code=201, tags=["clips"])
    def start_recording(session_id: str, body: S.StartRecording) -> dict:
        s = session(session_id)
        s.start_recording(body.max_seconds)
        return s.state()

    @app.delete("/api/sessions/{session_id}/recording", tags=["clips"])
    def stop_recording(session_id: str) -> dict:
        return session(session_id).stop_recording()

    @app.get("/api/sessions/{session_id}/clips", tags=["clips"])
    def list_clips(session_id: str) -> list[dict]:
        session(session_id)
        return clips.list(session_id)

    @app.get("/api/clips/{clip_id}/{file}", tags=["clips"])
    def download_clip(clip_id: str, file: str) -> FileResponse:
        try:
            disposition = "inline" if file.endswith((".html", ".json")) else "attachment"
            return FileResponse(
                clips.path(clip_id, file), filename=file, content_disposition_type=disposition
            )
        except ClipError as exc:
            raise HTTPException(404, str(exc)) from exc

    @app.delete("/api/clips/{clip_id}", status_code=204, tags=["clips"])
    def delete_clip(clip_id: str) -> None:
        try:
            clips.delete(clip_id)
        except ClipError as exc:
            raise HTTPException(404, str(exc)) from exc

    # --- playing ---------------------------------------------------------------------------
    @app.websocket("/api/sessions/{session_id}/control/{name}")
    async def control(websocket: WebSocket, session_id: str, name: str) -> None:
        """Held keys in, {"applied": seq, "tick": t} out each time a tick applies new input."""
        try:
            s = manager.get(session_id)
            human = s.take_control(name)
        except (KeyError, SessionError) as exc:
            await websocket.close(code=4404, reason=str(exc)[:120])
            return
        await websocket.accept()
        acks = asyncio.create_task(_send_acks(websocket, human))
        try:
            while True:
                try:
                    s.human_input(name, json.loads(await websocket.receive_text()))
                except (InputError, json.JSONDecodeError) as exc:
                    await websocket.send_json({"error": str(exc)})
        except (WebSocketDisconnect, RuntimeError, SessionError):
            pass
        finally:
            acks.cancel()
            human.connected = False  # the loop gives the player back to its agent

    # --- viewer and page -------------------------------------------------------------------
    @app.get("/viewer/{session_id}/", response_class=HTMLResponse, include_in_schema=False)
    def viewer_page(session_id: str) -> HTMLResponse:
        session(session_id)
        return HTMLResponse(VISER_CLIENT.read_text())

    @app.websocket("/viewer/{session_id}")
    async def viewer_socket(websocket: WebSocket, session_id: str) -> None:
        try:
            port = manager.get(session_id).viewer_port
        except KeyError:
            await websocket.close(code=4404)
            return
        await proxy_websocket(websocket, f"ws://127.0.0.1:{port}")

    @app.get("/", response_class=HTMLResponse, include_in_schema=False)
    def page() -> FileResponse:
        return FileResponse(WEB_DIR / "index.html")

    app.mount("/web", StaticFiles(directory=WEB_DIR), name="web")
    return app


def _methods_for(app: FastAPI, scope: dict) -> list[str]:
    methods = set()
    for route in app.router.routes:
        match, _ = route.matches({**scope, "type": "http"})
        if match is not Match.NONE and getattr(route, "methods", None):
            methods |= route.methods
    return sorted(methods)


def _start(body: S.CreateSession, manager: SessionManager) -> Scenario | RetakesConfig:
    if body.scenario:
        files = bundled_scenarios()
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


async def _send_acks(websocket: WebSocket, human) -> None:
    sent = -1
    while True:
        if human.applied_seq != sent:
            sent = human.applied_seq
            await websocket.send_json({"applied": sent, "at": human.applied_at})
        await asyncio.sleep(0.002)


def _write_json(path: Path, value: dict) -> None:
    atomic_write(path, lambda f: f.write(json.dumps(value, indent=2).encode()))
