"""The study's web app: the page a participant ranks clips on, the clip pages it embeds, and
the API behind it.

    GET  /                      the study page (web/study.html)
    GET  /api/plan?participant  the participant's scenarios and clips, each list in an order of
                                its own (seeded by the participant id, so a reload keeps it),
                                plus the scenarios already ranked; an id is made if none given
    GET  /clips/<id>.html       a clip's standalone page
    POST /api/responses         {participant, scenario, ranking: [clip ids, best first]}

Nothing served names a clip's configuration: the key in study.json stays on the server.
"""

from __future__ import annotations

import hashlib
import secrets
from pathlib import Path

import numpy as np
from fastapi import FastAPI, HTTPException
from fastapi.responses import FileResponse, JSONResponse
from pydantic import BaseModel, Field

from .store import RESPONSES_FILE, ResponseStore, Study, StudyError, check_participant

WEB_DIR = Path(__file__).resolve().parents[2] / "web"


class Response(BaseModel):
    participant: str
    scenario: str
    ranking: list[str] = Field(description="The scenario's clip ids, most human-like first.")


def create_study_app(study_dir: Path) -> FastAPI:
    """The app for one study folder (made by `study create`); raises StudyError if it is not
    one."""
    study_dir = Path(study_dir)
    study = Study.load(study_dir)
    store = ResponseStore(study_dir / RESPONSES_FILE)
    public = study.public()
    app = FastAPI(
        title="MLMove user study",
        version="1",
        description="Rank unlabeled clips of the same round by how human-like the movement is.",
    )

    @app.exception_handler(StudyError)
    async def _study_error(_request, exc: StudyError):
        return JSONResponse({"detail": str(exc)}, status_code=400)

    @app.get("/", include_in_schema=False)
    def page() -> FileResponse:
        return FileResponse(WEB_DIR / "study.html")

    @app.get("/study.js", include_in_schema=False)
    def script() -> FileResponse:
        return FileResponse(WEB_DIR / "study.js", media_type="text/javascript")

    @app.get("/api/plan")
    def plan(participant: str | None = None) -> dict:
        participant = participant or secrets.token_hex(6)
        check_participant(participant)
        seed = int.from_bytes(hashlib.sha256(participant.encode()).digest()[:8], "little")
        rng = np.random.default_rng(seed)

        def shuffled(items: list[str]) -> list[str]:
            return [items[k] for k in rng.permutation(len(items))]

        return {
            "participant": participant,
            "scenarios": [{"name": n, "clips": shuffled(public[n])} for n in shuffled([*public])],
            "done": store.done(participant),
        }

    @app.get("/clips/{name}", include_in_schema=False)
    def clip(name: str) -> FileResponse:
        clip_id = name.removesuffix(".html")
        if not name.endswith(".html") or clip_id not in study.configs:
            raise HTTPException(404, f"no clip {name!r}")
        return FileResponse(study_dir / "clips" / name, media_type="text/html")

    @app.post("/api/responses", status_code=201)
    def respond(response: Response) -> dict:
        check_participant(response.participant)
        study.check_ranking(response.scenario, response.ranking)
        store.add(response.participant, response.scenario, response.ranking)
        return {"stored": True, "done": store.done(response.participant)}

    return app
