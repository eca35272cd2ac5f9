"""Request bodies of the JSON API (validated by pydantic; FastAPI answers bad ones with 422)."""

from __future__ import annotations

from typing import Literal

from pydantic import BaseModel, ConfigDict, Field, model_validator

from simulator.constants import SITE_NAMES, SLOT_NAMES, TEAM_NAMES

from .sources import Source

# Literal[tuple] spells out the tuple's values, so the names have one definition.
Team = Literal[TEAM_NAMES]
Site = Literal[SITE_NAMES]
PlayerName = Literal[SLOT_NAMES]


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", strict=True, allow_inf_nan=False)


class RandomMode(_Strict):
    offense: int = Field(4, ge=1, le=5, description="CT players (they retake)")
    defense: int = Field(3, ge=0, le=5, description="T players (they defend the bomb)")
    bombsite: Site | None = None


class CreateSession(_Strict):
    """Start from one of: a bundled scenario by name, a scenario object, the retakes random
    mode, or another session's current state (default: random mode, 4 v 3)."""

    scenario: str | None = Field(None, description="a scenario name (GET /api/scenarios)")
    setup: dict | None = Field(None, description="a scenario object (the scenario file format)")
    random: RandomMode | None = None
    from_session: str | None = Field(None, description="id of a session you hold")
    sources: dict[PlayerName, Source] = Field(
        default_factory=dict, description="movement source per player"
    )
    default_source: Source = Field("mlmove", description="for players not in sources")
    seed: int = Field(0, ge=0, le=2**31 - 1)
    auto_restart: bool = Field(True, description="start a new round 3 s after one ends")
    paused: bool = Field(False, description="start paused at the round's first tick")

    @model_validator(mode="after")
    def _one_start(self) -> CreateSession:
        given = [k for k in ("scenario", "setup", "random", "from_session") if getattr(self, k)]
        if len(given) > 1:
            raise ValueError(
                f"give at most one of scenario, setup, random, from_session; got {given}"
            )
        return self


class SetSource(_Strict):
    source: Source = Field(..., description="human: control it through the control websocket")


class MovePlayer(_Strict):
    position: list[float] | None = Field(
        None, min_length=2, max_length=3, description="x, y[, z]; snapped to the nav mesh"
    )
    yaw: float | None = Field(None, ge=-360.0, le=360.0)
    pitch: float | None = Field(None, ge=-89.0, le=89.0)
    health: int | None = Field(None, ge=1, le=100)


class AddPlayer(_Strict):
    team: Team
    position: list[float] | None = Field(None, min_length=3, max_length=3)


class SetBombsite(_Strict):
    bombsite: Site


class Restart(_Strict):
    new_random: bool = Field(False, description="in random mode: a fresh random start")


class SetClock(_Strict):
    speed: float | None = Field(None, ge=0.25, le=8.0)
    paused: bool | None = None


class Step(_Strict):
    ticks: int = Field(1, ge=1, le=1280)


Saved = Literal["setup", "current"]
SAVED_HELP = "setup: the round's start (what restarts play); current: the live state now"


class SaveScenario(_Strict):
    name: str = Field(..., pattern=r"^[A-Za-z0-9_-]{1,64}$")
    overwrite: bool = False
    what: Saved = Field("setup", description=SAVED_HELP)


class SetEditing(_Strict):
    editing: bool = Field(
        ..., description="true: edit the setup (paused at its start); false: play it"
    )


class SetTimeLeft(_Strict):
    seconds: float = Field(..., gt=0.0, le=40.0, description="the setup's round time")


class StartRecording(_Strict):
    max_seconds: float = Field(60.0, gt=0.0, le=300.0)


class SetView(_Strict):
    """What the session's viewers draw; fields left out stay as they are."""

    selected: PlayerName | None = Field(None, description="whose danger box, aim and arrows")
    overlay_team: Literal["CT", "T", "none"] | None = Field(
        None, description="whose knowledge of the enemy is drawn (none: no overlays)"
    )
    place_labels: bool | None = None
    hidden_enemies: list[PlayerName] | None = Field(
        None, max_length=10, description="players whose probability lines are not drawn"
    )
    follow: bool | None = Field(None, description="the camera follows the selected player")


class Rewind(_Strict):
    tick: int = Field(..., ge=0, le=2**31 - 1, description="a tick of this round that has passed")
    reseed: bool = Field(True, description="play on with new dice (false: replay as it went)")


class Zoom(_Strict):
    """A wheel turn over the view: zoom about the point under the pointer."""

    x: float = Field(
        ..., ge=-1.0, le=1.0, description="the pointer across the view, left -1, right 1"
    )
    y: float = Field(..., ge=-1.0, le=1.0, description="bottom -1, top 1")
    factor: float = Field(..., ge=0.2, le=5.0, description="the camera's height × factor")
