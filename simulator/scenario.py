"""Round start states: validated scenario files and the retakes random mode."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator, model_validator

from simulator.map import Map

from .constants import MAX_HEALTH, MAX_PLAYERS_PER_TEAM, ROUND_TIME
from .spawns import SPAWNS
from .weapons import DEFAULT_WEAPON, WEAPON_NAMES

POSITION_TOLERANCE = 24.0  # a scenario position may sit this far above or below the floor


class ScenarioError(ValueError):
    """A scenario that cannot start a round; the message names the field and what is allowed."""


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", allow_inf_nan=False, frozen=True)


Vec3 = tuple[float, float, float]


class PlayerSpec(_Strict):
    team: Literal["CT", "T"]
    position: Vec3
    yaw: float = Field(0.0, ge=-360.0, le=360.0)
    pitch: float = Field(0.0, ge=-89.0, le=89.0)
    health: int = Field(MAX_HEALTH, ge=1, le=MAX_HEALTH)
    armor: int = Field(100, ge=0, le=100)
    helmet: bool = True
    weapon: str | None = None  # default: m4a4 for CT, ak47 for T
    defuse_kit: bool | None = None  # default: CTs have one
    crouching: bool = False

    @field_validator("weapon")
    @classmethod
    def _known_weapon(cls, v: str | None) -> str | None:
        if v is not None and v not in WEAPON_NAMES:
            raise ValueError(f"unknown weapon {v!r}; allowed: {', '.join(WEAPON_NAMES)}")
        return v


class Scenario(_Strict):
    """A round's start: players (at most 5 a team), bombsite, bomb position and time left."""

    bombsite: Literal["A", "B"]
    bomb_position: Vec3 | None = None  # default: the site's plant position
    time_left: float = Field(ROUND_TIME, gt=0.0, le=ROUND_TIME)
    players: list[PlayerSpec]

    @model_validator(mode="after")
    def _team_sizes(self) -> Scenario:
        for team in ("CT", "T"):
            n = sum(p.team == team for p in self.players)
            if n > MAX_PLAYERS_PER_TEAM:
                raise ValueError(f"players: {n} on team {team}; at most {MAX_PLAYERS_PER_TEAM}")
        if not any(p.team == "CT" for p in self.players):
            raise ValueError("players: at least one CT is needed (the offense defuses)")
        return self


# the shipped scenarios/ folder sits beside the simulator package in a checkout and a wheel
BUNDLED_DIR = Path(__file__).resolve().parents[1] / "scenarios"


def bundled_scenarios() -> dict[str, Path]:
    """The example scenarios shipped in scenarios/ (name -> file)."""
    return {p.stem: p for p in sorted(BUNDLED_DIR.glob("*.json"))}


def scenario_files(folder: Path | str, limit: int | None = None) -> list[Path]:
    """A folder's scenario files (*.json) in name order (the first `limit`), each loaded once
    so that a bad one fails before anything is played (a ScenarioError naming it); [] when
    the folder holds none."""
    files = sorted(Path(folder).glob("*.json"))[:limit]
    for path in files:
        try:
            parse_scenario(path)
        except ScenarioError as exc:
            raise ScenarioError(f"scenario {path}: {exc}") from exc
    return files


def parse_scenario(data: dict | str | Path) -> Scenario:
    """A Scenario from a dict, JSON text or a JSON file; errors name the field."""
    if isinstance(data, Path):
        try:
            data = data.read_text()
        except OSError as exc:
            raise ScenarioError(f"cannot read scenario file: {exc}") from exc
    try:
        if isinstance(data, str):
            data = json.loads(data)
        return Scenario.model_validate(data)
    except json.JSONDecodeError as exc:
        raise ScenarioError(f"scenario is not valid JSON: {exc}") from exc
    except ValidationError as exc:
        raise ScenarioError(_describe(exc)) from exc


def _describe(exc: ValidationError) -> str:
    lines = []
    for err in exc.errors():
        where = ".".join(str(p) for p in err["loc"]) or "scenario"
        lines.append(f"{where}: {err['msg']}")
    return "invalid scenario: " + "; ".join(lines)


def check_on_mesh(world: Map, scenario: Scenario) -> np.ndarray:
    """Every player position, then the bomb, snapped to its floor (rows of a (n+1, 3) array)."""
    points = [p.position for p in scenario.players] + [_bomb(world, scenario)]
    names = [f"players.{i}.position" for i in range(len(scenario.players))] + ["bomb_position"]
    return np.array([snap_to_mesh(world, n, p) for n, p in zip(names, points, strict=True)])


def snap_to_mesh(world: Map, field: str, point) -> np.ndarray:
    """The point on its floor; off the walkable mesh raises ScenarioError naming the field and
    the nearest valid point."""
    point = np.asarray(point, dtype=np.float64)
    area, floor = world.area_at(point)[0], world.floor_z(point)[0]
    if area < 0 or not abs(point[2] - floor) <= POSITION_TOLERANCE:
        nearest = nearest_valid_point(world, point)
        raise ScenarioError(
            f"{field} {tuple(point.round(1).tolist())} is off the nav mesh; "
            f"nearest valid point is {tuple(nearest.round(1).tolist())}"
        )
    return np.r_[point[:2], floor]


def nearest_valid_point(world: Map, point: np.ndarray) -> np.ndarray:
    area = world.nearest_area(point)[0]
    xy = np.clip(point[:2], world.nav.box_min[area], world.nav.box_max[area])
    return np.r_[xy, world.floor_in_area(area, xy)]


def _bomb(world: Map, scenario: Scenario) -> np.ndarray:
    if scenario.bomb_position is not None:
        return np.array(scenario.bomb_position)
    return world.plant_position(scenario.bombsite)


class RetakesConfig(_Strict):
    """Retakes random mode: a random (or given) site, per-site spawns, one T at the bomb."""

    offense: int = Field(4, ge=1, le=MAX_PLAYERS_PER_TEAM)
    defense: int = Field(3, ge=0, le=MAX_PLAYERS_PER_TEAM)
    bombsite: Literal["A", "B"] | None = None


def random_retake(world: Map, config: RetakesConfig, rng: np.random.Generator) -> Scenario:
    """Draw a scenario: the bomb at the site's plant spot, one T beside it, the other players on
    distinct spawn areas of their team's set for that site, facing the bomb."""
    site = config.bombsite or ("A", "B")[int(rng.integers(2))]
    bomb = world.plant_position(site)
    players = []
    for team, count in (("CT", config.offense), ("T", config.defense)):
        pool = world.index_of(SPAWNS[site][team])
        chosen = rng.choice(len(pool), size=count, replace=False)
        for k, slot in enumerate(chosen):
            at = world.centres[pool[slot]]
            if team == "T" and k == 0:
                at = bomb + [40.0, 0.0, 0.0] if _walkable(world, bomb + [40, 0, 0]) else bomb
            yaw = math.degrees(math.atan2(bomb[1] - at[1], bomb[0] - at[0]))
            players.append(
                PlayerSpec(
                    team=team, position=tuple(at), yaw=round(yaw, 3), weapon=DEFAULT_WEAPON[team]
                )
            )
    return Scenario(bombsite=site, bomb_position=tuple(bomb), players=players)


def _walkable(world: Map, point: np.ndarray) -> bool:
    return bool(world.area_at(point)[0] >= 0)
