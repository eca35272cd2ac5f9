"""Response bodies of the JSON API: what /docs shows and what the service sends."""

from __future__ import annotations

from typing import Literal

from pydantic import BaseModel, Field

from simulator.scenario import Scenario

from .schemas import PlayerName, Site, Team
from .sources import Source


class ErrorBody(BaseModel):
    detail: str


ERROR_RESPONSES = {
    400: {"model": ErrorBody, "description": "the request cannot be carried out (says why)"},
    404: {"model": ErrorBody, "description": "no such session or clip"},
    409: {"model": ErrorBody, "description": "a scenario of that name exists"},
    429: {"model": ErrorBody, "description": "too many sessions"},
}


class PlayerState(BaseModel):
    name: PlayerName
    team: Team
    source: Source
    alive: bool
    health: float
    armor: float
    helmet: bool
    defuse_kit: bool
    weapon: str
    ammo: int = Field(description="rounds in the magazine")
    position: list[float] = Field(description="x, y, z")
    yaw: float
    pitch: float
    place: str = Field(description='the map place it stands in ("" where unnamed)')
    intent: str = Field(
        description='the movement it is carrying out, e.g. "run NE" ("" for a human)'
    )


class Kill(BaseModel):
    tick: int
    killer: PlayerName
    victim: PlayerName
    position: list[float] = Field(description="where the victim fell: x, y, z")


class ViewState(BaseModel):
    """What the session's viewers draw (PUT .../view changes it; clicking a player selects it)."""

    selected: PlayerName
    overlay_team: Literal["CT", "T", "none"]
    place_labels: bool
    hidden_enemies: list[PlayerName]
    follow: bool


class RoundOutcome(BaseModel):
    winner: Team
    reason: str = Field(description="bomb_exploded | bomb_defused | offense_eliminated")
    end_tick: int


class TimelineState(BaseModel):
    """The ticks of this round one can rewind to (POST .../rewind), every `every` ticks."""

    first: int
    last: int = Field(description="the latest tick this round has reached")
    every: int


class SessionState(BaseModel):
    id: str
    round: int = Field(description="rounds started in this session (a restart or edit counts)")
    tick: int
    seconds_to_explosion: float
    bombsite: Site
    bomb_position: list[float]
    players: list[PlayerState]
    result: RoundOutcome | None = Field(description="null while the round runs")
    kills: list[Kill] = Field(description="this round's, in order")
    timeline: TimelineState
    view: ViewState
    speed: float
    paused: bool
    recording: bool
    worst_tick_lag_ms: float
    random_mode: bool
    editing: bool = Field(
        description="edit mode: paused at the setup's start; edits change the setup"
    )
    setup_time_left: float = Field(
        description="the setup's round time (s), what a restart starts with"
    )
    error: str | None = Field(description="the last failure inside the game loop (it pauses)")


class CreatedSession(SessionState):
    viewer: str = Field(description="the session's viewer page")


class SavedScenario(BaseModel):
    name: str = Field(description='start a session from it with {"scenario": name}')


class ScenarioList(BaseModel):
    shipped: list[str] = Field(description="read-only, shipped with the project")
    saved: list[str] = Field(description="saved from sessions, in the data folder")


class ClipMeta(BaseModel):
    id: str
    session: str = Field(description="a hash of the recording session's id")
    start_tick: int
    end_tick: int
    seconds: float
    # clips stored before the rename named this "controllers"; they list with none
    sources: dict[str, str] = Field(default_factory=dict, description="player -> source")
    scenario: Scenario = Field(description="the round's start state")
    bytes: int = Field(description="size of the clip's files")


class ControlAck(BaseModel):
    """Sent on the control websocket each time a tick applies new input."""

    applied: int = Field(description="the seq of the latest input message applied")
    at: float = Field(description="when, in seconds of the server's monotonic clock")


class ControlError(BaseModel):
    """Sent on the control websocket for a malformed message (the socket stays open)."""

    error: str
