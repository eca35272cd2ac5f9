"""The study's web app: the page a participant answers on, the clip pages it embeds, and the
API behind it. Every call names the participant by the token of their invitation link.

    GET  /                      the study page (web/study.html): consent, then the scenarios
    GET  /api/intro?token       the consent and instruction texts, the experience question,
                                and where this participant stands (consented, completed)
    POST /api/consent           {token, agree, experience}: final, once
    GET  /api/plan?token        the scenarios and clips, each list in an order of its own
                                (seeded by the token, so a reload keeps it), each scenario's
                                clip length, and the scenarios already ranked
    GET  /clips/<id>.html?token a clip's standalone page; its first load per participant is
                                recorded (a ranking sooner than a clip's length after it is
                                refused)
    POST /api/responses         {token, scenario, ranking (best first), shown (on-screen
                                order), watch {clip: {seconds, ended}}}: final, once

Nothing served names a clip's configuration, and every clip of a study is served with the
same headers and the same length (create pads them), so only the motion differs. No API docs
are served: participants get the page and nothing else.
"""

from __future__ import annotations

import hashlib
import time
from pathlib import Path

import numpy as np
from fastapi import FastAPI, HTTPException
from fastapi.responses import FileResponse, JSONResponse, Response
from pydantic import BaseModel, Field

from .store import (
    RESPONSES_FILE,
    AlreadyAnswered,
    NotInvited,
    ResponseStore,
    Study,
    StudyError,
)

WEB_DIR = Path(__file__).resolve().parents[2] / "web"
CLIP_HEADERS = {"Cache-Control": "no-store"}  # no Last-Modified or ETag: nothing per clip
MAX_CLIPS = 64  # per scenario: longer lists in an answer are refused before any check
VIEW_SLACK = 1.0  # s: a clip's load to its ranking may be this much shorter than the clip


class Consent(BaseModel):
    token: str = Field(max_length=64)
    agree: bool
    experience: str | None = Field(None, max_length=200)


class Watch(BaseModel):
    seconds: float = Field(ge=0.0, le=86400.0)
    ended: bool


class Answer(BaseModel):
    token: str = Field(max_length=64)
    scenario: str = Field(max_length=200)
    ranking: list[str] = Field(
        max_length=MAX_CLIPS, description="The scenario's clip ids, most human-like first."
    )
    shown: list[str] = Field(
        max_length=MAX_CLIPS, description="The same clip ids in their on-screen order."
    )
    watch: dict[str, Watch] = Field(max_length=MAX_CLIPS)


def create_study_app(study_dir: Path) -> FastAPI:
    """The app for one study folder (made by `study create`); raises StudyError if it is not
    one."""
    study_dir = Path(study_dir)
    study = Study.load(study_dir)
    store = ResponseStore(study_dir / RESPONSES_FILE)
    public = study.public()
    app = FastAPI(title="MLMove user study", docs_url=None, redoc_url=None, openapi_url=None)

    for error, status in ((NotInvited, 403), (AlreadyAnswered, 409), (StudyError, 400)):
        app.add_exception_handler(error, _handler(status))

    @app.get("/", include_in_schema=False)
    def page() -> FileResponse:
        return FileResponse(WEB_DIR / "study.html")

    @app.get("/study.js", include_in_schema=False)
    def script() -> FileResponse:
        return FileResponse(WEB_DIR / "study.js", media_type="text/javascript")

    @app.get("/api/intro")
    def intro(token: str = "") -> dict:
        who = store.participant(token)
        return {
            **study.texts,
            "consented": bool(who["consented"]),
            "declined": bool(who["declined"]),
            "completion_code": who["completion_code"],
        }

    @app.post("/api/consent")
    def consent(answer: Consent) -> dict:
        choices = study.texts.get("experience_choices") or []
        if answer.agree and choices and answer.experience not in choices:
            raise StudyError(f"experience must be one of {choices}; got {answer.experience!r}")
        store.consent(answer.token, answer.agree, answer.experience)
        return {"stored": True}

    @app.get("/api/plan")
    def plan(token: str = "") -> dict:
        _consented(store, token)
        rng = np.random.default_rng(int.from_bytes(hashlib.sha256(token.encode()).digest()[:8]))

        def shuffled(items: list[str]) -> list[str]:
            return [items[k] for k in rng.permutation(len(items))]

        scenarios = [
            {"name": n, "clips": shuffled(public[n]), "seconds": study.windows[n]}
            for n in shuffled([*public])
        ]
        return {"scenarios": scenarios, "done": store.done(token)}

    @app.get("/clips/{name}", include_in_schema=False)
    def clip(name: str, token: str = "") -> Response:
        clip_id = name.removesuffix(".html")
        if not name.endswith(".html") or clip_id not in study.configs:
            raise HTTPException(404, f"no clip {name!r}")
        _consented(store, token)
        store.viewed(token, clip_id)
        body = (study_dir / "clips" / name).read_bytes()
        return Response(body, media_type="text/html; charset=utf-8", headers=CLIP_HEADERS)

    @app.post("/api/responses", status_code=201)
    def respond(answer: Answer) -> dict:
        _consented(store, answer.token)
        study.check_ranking(answer.scenario, answer.ranking)
        study.check_ranking(answer.scenario, answer.shown, "the on-screen order")
        _check_watched(study, store, answer)
        store.add(
            answer.token,
            answer.scenario,
            answer.ranking,
            answer.shown,
            {c: w.model_dump() for c, w in answer.watch.items()},
        )
        done = store.done(answer.token)
        code = store.complete(answer.token) if len(done) == len(public) else None
        return {"stored": True, "done": done, "completion_code": code}

    return app


def _handler(status: int):
    async def handle(_request, exc: StudyError):
        return JSONResponse({"detail": str(exc)}, status_code=status)

    return handle


def _consented(store: ResponseStore, token: str) -> None:
    who = store.participant(token)
    if not who["consented"]:
        raise NotInvited("the consent page must be answered (and agreed to) first")


def _check_watched(study: Study, store: ResponseStore, answer: Answer) -> None:
    """Every clip watched to its end once (the page's record), and loaded at least its length
    before the ranking (the server's)."""
    seconds = study.windows[answer.scenario]
    first = store.first_views(answer.token)
    now = time.time()
    for position, clip_id in enumerate(answer.shown, start=1):
        watch = answer.watch.get(clip_id)
        if watch is None or not watch.ended:
            raise StudyError(f"clip {position} has not been watched to its end yet")
    for position, clip_id in enumerate(answer.shown, start=1):
        if clip_id not in first or now - first[clip_id] < seconds - VIEW_SLACK:
            raise StudyError(
                f"clip {position} was loaded less than its length ({seconds:.1f} s) ago; "
                "watch every clip to its end first"
            )
