"""The sandbox service: the JSON API (OpenAPI at /docs), the page (web/), each session's viser
viewer behind the same port (/viewer/<id>/, websocket proxied to the session's own viser
server on loopback) and the control websocket for playing as a player. The routes live in
routes/, a router per resource; this module assembles them."""

from __future__ import annotations

from contextlib import asynccontextmanager

from fastapi import FastAPI
from fastapi.exceptions import RequestValidationError
from fastapi.openapi.docs import get_swagger_ui_html
from fastapi.responses import HTMLResponse, JSONResponse
from fastapi.staticfiles import StaticFiles
from starlette.exceptions import HTTPException as StarletteHTTPException
from starlette.middleware.trustedhost import TrustedHostMiddleware
from starlette.routing import Match
from swagger_ui_bundle import swagger_ui_path

from simulator.map import load_map
from simulator.scenario import ScenarioError

from .clips import ClipStore
from .config import ServiceConfig
from .errors import SessionError
from .manager import SessionLimitError, SessionManager
from .responses import ERROR_RESPONSES
from .routes import ROUTERS
from .routes.viewer import WEB_DIR
from .warm import warm_up

__all__ = ["ServiceConfig", "create_app"]


def create_app(config: ServiceConfig | None = None) -> FastAPI:
    config = config or ServiceConfig()
    manager = SessionManager(load_map(), config.max_sessions)

    @asynccontextmanager
    async def lifespan(_app):
        warm_up(manager.world)  # before the server accepts anyone (see warm.py)
        yield
        manager.close()

    app = FastAPI(
        responses=ERROR_RESPONSES,
        title="MLMove sandbox",
        version="1",
        description="Watch, edit, play with and record retakes rounds of MLMove and baselines.",
        lifespan=lifespan,
        docs_url=None,  # served below from local files: FastAPI's pages load from a CDN
        redoc_url=None,
    )
    app.add_middleware(TrustedHostMiddleware, allowed_hosts=list(config.allowed_hosts))
    app.state.config, app.state.manager = config, manager
    app.state.clips = ClipStore(config.clips_dir, config.max_clips)
    _add_error_handlers(app)
    for router in ROUTERS:
        app.include_router(router)
    app.mount("/web", StaticFiles(directory=WEB_DIR), name="web")
    _add_docs(app)
    return app


def _add_docs(app: FastAPI) -> None:
    """Swagger UI at /docs from the swagger-ui-bundle package's files (no network needed)."""
    app.mount("/docs-assets", StaticFiles(directory=swagger_ui_path), name="docs-assets")

    @app.get("/docs", include_in_schema=False)
    def docs() -> HTMLResponse:
        return get_swagger_ui_html(
            openapi_url=app.openapi_url,
            title=f"{app.title}: API",
            swagger_js_url="/docs-assets/swagger-ui-bundle.js",
            swagger_css_url="/docs-assets/swagger-ui.css",
            swagger_favicon_url="/favicon.ico",
        )


def _add_error_handlers(app: FastAPI) -> None:
    """Errors a client caused become a 4xx with {"detail": what was wrong}."""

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

    @app.exception_handler(RequestValidationError)
    async def _invalid(_request, exc: RequestValidationError):
        return JSONResponse({"detail": validation_details(exc.errors())}, status_code=422)

    @app.exception_handler(ScenarioError)
    async def _scenario_error(_request, exc: ScenarioError):
        return JSONResponse({"detail": str(exc)}, status_code=400)


def _methods_for(app: FastAPI, scope: dict) -> list[str]:
    methods = set()
    for route in app.router.routes:
        match, _ = route.matches({**scope, "type": "http"})
        if match is not Match.NONE and getattr(route, "methods", None):
            methods |= route.methods
    return sorted(methods)


MAX_MESSAGE = 300  # characters of one validation message (a message may quote the input)


def validation_details(errors) -> list[dict]:
    """What was wrong, per field: FastAPI's shape without the offending input, which may be
    huge or not representable in JSON (NaN, Infinity)."""
    return [
        {"loc": list(e["loc"]), "msg": str(e["msg"])[:MAX_MESSAGE], "type": e["type"]}
        for e in errors
    ]
