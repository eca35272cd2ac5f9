"""Scenarios: the shipped ones (read-only), the ones users saved (in the data folder), and a
session's setup or its current state downloaded or saved as one."""

from __future__ import annotations

from typing import Annotated

from fastapi import APIRouter, HTTPException, Query, Response

from simulator.files import write_json
from simulator.scenario import Scenario, bundled_scenarios

from .. import schemas as S
from ..deps import Config, SessionOf
from ..responses import SavedScenario, ScenarioList
from ..scenarios import saved_scenarios

router = APIRouter(tags=["scenarios"])


@router.get("/api/sessions/{session_id}/scenario")
def download_scenario(
    s: SessionOf,
    response: Response,
    what: Annotated[S.Saved, Query(description=S.SAVED_HELP)] = "setup",
) -> Scenario:
    response.headers["Content-Disposition"] = f'attachment; filename="{what}.json"'
    return _scenario(s, what)


def _scenario(s, what: str) -> Scenario:
    return s.setup() if what == "setup" else s.current_scenario()


@router.post("/api/sessions/{session_id}/scenario", status_code=201)
def save_scenario(s: SessionOf, body: S.SaveScenario, config: Config) -> SavedScenario:
    """Into the data folder; a shipped scenario's name is refused, an existing saved one needs
    overwrite, and at most max_scenarios are kept."""
    if body.name in bundled_scenarios():
        raise HTTPException(409, f"{body.name!r} is a shipped scenario; choose another name")
    saved = saved_scenarios(config.scenarios_dir)
    if body.name in saved and not body.overwrite:
        raise HTTPException(
            409, f"scenario {body.name!r} exists; pass overwrite=true to replace it"
        )
    if body.name not in saved and len(saved) >= config.max_scenarios:
        raise HTTPException(409, f"at most {config.max_scenarios} saved scenarios; delete some")
    write_json(
        config.scenarios_dir / f"{body.name}.json",
        _scenario(s, body.what).model_dump(mode="json"),
        indent=2,
    )
    return SavedScenario(name=body.name)


@router.get("/api/scenarios")
def list_scenarios(config: Config) -> ScenarioList:
    """Names a session can start from (`scenario` in the create request)."""
    return ScenarioList(
        shipped=sorted(bundled_scenarios()), saved=sorted(saved_scenarios(config.scenarios_dir))
    )
