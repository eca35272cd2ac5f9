"""The page and each session's viser viewer: its client page, and its websocket proxied to the
session's own viser server on loopback (so everything works behind one port)."""

from __future__ import annotations

from pathlib import Path

from fastapi import APIRouter, WebSocket
from fastapi.responses import FileResponse, HTMLResponse, Response

from sandbox.view import radar, scene
from sandbox.view.guarded import SECRET_HEADER

from ..clips import VISER_CLIENT
from ..deps import Manager, SessionOf
from ..proxy import proxy_websocket

WEB_DIR = Path(__file__).resolve().parents[3] / "web"

router = APIRouter(include_in_schema=False)


@router.get("/", response_class=HTMLResponse)
def page() -> FileResponse:
    return FileResponse(WEB_DIR / "index.html")


@router.get("/favicon.ico")
def favicon() -> FileResponse:
    return FileResponse(WEB_DIR / "favicon.svg", media_type="image/svg+xml")


@router.get("/api/legend")
def legend() -> dict:
    """The view's colours, for the page's legend (one definition: the scene's)."""
    return {
        "teams": scene.TEAM_COLOURS,
        "dead": scene.DEAD,
        "enemies": scene.ENEMY_COLOURS,
        "selected": scene.SELECTED,
        "arrows": scene.ARROWS,
        "aim": scene.AIM,
        "kill": scene.KILL,
        "bomb": scene.BOMB,
    }


@router.get("/api/map")
def map_preview(manager: Manager) -> dict:
    """What the page needs to draw the map and players in 2-D while the 3-D view loads (tens
    of seconds in software WebGL): the radar picture, the world box it covers, and the 3-D
    view's first framing (the point it looks down on, the world height it shows)."""
    world = manager.world
    return {
        "image": "/api/map/radar.jpg",
        "bounds": radar.radar_bounds(world),
        "view": {"centre": scene.view_centre(world)[:2].tolist(), "height": scene.VISIBLE_HEIGHT},
    }


@router.get("/api/map/radar.jpg")
def radar_picture(manager: Manager) -> Response:
    return Response(radar.radar_jpeg(manager.world), media_type="image/jpeg")


@router.get("/viewer/{session_id}/", response_class=HTMLResponse)
def viewer_page(_session: SessionOf) -> HTMLResponse:
    """viser's client page (404 unless the session exists); it connects to /viewer/<id>."""
    return HTMLResponse(VISER_CLIENT.read_text())


@router.websocket("/viewer/{session_id}")
async def viewer_socket(websocket: WebSocket, session_id: str, manager: Manager) -> None:
    try:
        session = manager.get(session_id)
    except KeyError:
        await websocket.close(code=4404)
        return
    secret = {SECRET_HEADER: session.viewer.secret}
    await proxy_websocket(websocket, f"ws://127.0.0.1:{session.viewer.port}", secret)
