"""Scenarios: the bundled ones, and a session's current state downloaded or saved as one."""

from __future__ import annotations

import json
from pathlib import Path

from fastapi import APIRouter, HTTPException, Response

from simulator.files import atomic_write
from simulator.scenario import Scenario, bundled_scenarios

from .. import schemas as S
from ..deps import Config, SessionOf
from ..responses import SavedScenario

router = APIRouter(tags=["scenarios"])


@router.get("/api/sessions/{session_id}/scenario")
def download_scenario(s: SessionOf, response: Response) -> Scenario:
    response.headers["Content-Disposition"] = 'attachment; filename="scenario.json"'
    return s.current_scenario()


@router.post("/api/sessions/{session_id}/scenario", status_code=201)
def save_scenario(s: SessionOf, body: S.SaveScenario, config: Config) -> SavedScenario:
    path = config.scenarios_dir / f"{body.name}.json"
    if path.exists() and not body.overwrite:
        raise HTTPException(
            409, f"scenario {body.name!r} exists; pass overwrite=true to replace it"
        )
    _write_json(path, s.current_scenario().model_dump(mode="json"))
    return SavedScenario(name=body.name, path=str(path))


@router.get("/api/scenarios")
def list_scenarios() -> list[str]:
    return sorted(bundled_scenarios())


def _write_json(path: Path, value: dict) -> None:
    atomic_write(path, lambda f: f.write(json.dumps(value, indent=2).encode()))
