"""What the Agent API hands out and takes in: commands, observations, events, results."""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, fields

import numpy as np

from . import _layout as L
from .constants import TICK_RATE
from .weapons import WEAPON_NAMES


class CommandError(ValueError):
    """A command that cannot be applied; names the player and the field."""


@dataclass(frozen=True)
class Command:
    """One player's user command for a tick, shaped like the game's: forward and side move in
    -1..1 (keys give -1, 0, 1; bots may use any value), buttons, and view deltas in degrees
    (yaw counter-clockwise, pitch positive looking down)."""

    forward: float = 0.0
    side: float = 0.0
    walk: bool = False
    crouch: bool = False
    jump: bool = False
    fire: bool = False
    reload: bool = False
    use: bool = False
    yaw_delta: float = 0.0
    pitch_delta: float = 0.0

    @classmethod
    def parse(cls, player: str, value: Command | dict) -> Command:
        if isinstance(value, Command):
            cmd = value
        elif isinstance(value, dict):
            unknown = set(value) - {f.name for f in fields(cls)}
            if unknown:
                allowed = ", ".join(f.name for f in fields(cls))
                raise CommandError(
                    f"{player}: unknown command field(s) {sorted(unknown)}; allowed: {allowed}"
                )
            cmd = cls(**value)
        else:
            raise CommandError(f"{player}: a command is a Command or a dict, got {type(value)}")
        cmd.check(player)
        return cmd

    def check(self, player: str) -> None:
        for name in ("forward", "side", "yaw_delta", "pitch_delta"):
            v = getattr(self, name)
            if not isinstance(v, int | float) or not math.isfinite(v):
                raise CommandError(f"{player}.{name} must be a finite number, got {v!r}")
        for name in ("forward", "side"):
            if not -1.0 <= getattr(self, name) <= 1.0:
                raise CommandError(f"{player}.{name} must lie in -1..1, got {getattr(self, name)}")

    @property
    def buttons(self) -> int:
        return (
            (L.B_WALK if self.walk else 0)
            | (L.B_CROUCH if self.crouch else 0)
            | (L.B_JUMP if self.jump else 0)
            | (L.B_FIRE if self.fire else 0)
            | (L.B_RELOAD if self.reload else 0)
            | (L.B_USE if self.use else 0)
        )


@dataclass(frozen=True)
class Event:
    kind: str  # shoot | hurt | elimination
    tick: int
    source: str
    target: str | None = None
    damage: float = 0.0
    headshot: bool = False
    health_after: float = 0.0

    @classmethod
    def from_row(cls, row: np.ndarray) -> Event:
        kind, _game, tick, source, target, damage, headshot, health = row
        return cls(
            L.EVENT_NAMES[int(kind)],
            int(tick),
            L.SLOT_NAMES[int(source)],
            L.SLOT_NAMES[int(target)] if target >= 0 else None,
            float(damage),
            bool(headshot),
            float(health),
        )


@dataclass(frozen=True)
class RoundResult:
    winner: str  # "CT" or "T"
    reason: str  # bomb_exploded | bomb_defused | offense_eliminated
    end_tick: int


@functools.lru_cache(maxsize=256)
def _team_names(team: tuple[int, ...], present: tuple[int, ...]) -> tuple[str, ...]:
    """Team names of the slots ("" for an empty one): they change only when the roster
    does, so each distinct roster is looked up once."""
    return tuple(L.TEAM_NAMES[t] if p == 1 else "" for t, p in zip(team, present, strict=True))


@functools.lru_cache(maxsize=256)
def _weapon_names(weapons: tuple[int, ...]) -> tuple[str, ...]:
    return tuple(WEAPON_NAMES[w] for w in weapons)


@dataclass(frozen=True)
class Observation:
    """The full state of one game at a tick (arrays over the 10 player slots, CT0-4 then T0-4;
    absent slots have present=False) plus the events since the previous observe()."""

    tick: int
    names: tuple[str, ...]
    present: np.ndarray
    alive: np.ndarray
    team: tuple[str, ...]  # "CT", "T", or "" for an empty slot
    is_t: np.ndarray  # (10,) bool: on the defense (T); what visibility and features take
    position: np.ndarray  # (10, 3) feet
    velocity: np.ndarray  # (10, 3)
    yaw: np.ndarray
    pitch: np.ndarray
    aim_punch: np.ndarray  # (10, 2) pitch, yaw degrees that recoil adds to where shots go
    health: np.ndarray
    armor: np.ndarray
    helmet: np.ndarray
    defuse_kit: np.ndarray
    weapon: tuple[str, ...]
    ammo: np.ndarray
    walking: np.ndarray
    crouching: np.ndarray
    airborne: np.ndarray
    defusing: np.ndarray
    area: np.ndarray  # nav area index under each player
    bombsite: str
    bomb_position: np.ndarray
    seconds_to_explosion: float
    events: tuple[Event, ...]
    result: RoundResult | None

    @classmethod
    def from_arrays(cls, pf, pi, gf, gi, events, result) -> Observation:
        # one copy of each state block, then a contiguous row per field: every observe()
        # of every agent tick pays for this (a field's own numpy op costs ~3 µs)
        f, i, g = pf.T.copy(), pi.T.copy(), gi.tolist()
        flags = i == 1
        obs = object.__new__(cls)  # the fields as __init__ would set them, without its
        obs.__dict__.update(  # per-field frozen setattr (a third of the cost)
            tick=g[L.TICK],
            names=L.SLOT_NAMES,
            present=flags[L.PRESENT],
            alive=flags[L.ALIVE],
            team=_team_names(tuple(i[L.TEAM].tolist()), tuple(i[L.PRESENT].tolist())),
            is_t=flags[L.TEAM] & flags[L.PRESENT],
            position=pf[:, L.X : L.Z + 1].copy(),
            velocity=pf[:, L.VX : L.VZ + 1].copy(),
            yaw=f[L.YAW],
            pitch=f[L.PITCH],
            aim_punch=pf[:, L.PUNCH_PITCH : L.PUNCH_YAW + 1].copy(),
            health=f[L.HEALTH],
            armor=f[L.ARMOR],
            helmet=flags[L.HELMET],
            defuse_kit=flags[L.KIT],
            weapon=_weapon_names(tuple(i[L.WEAPON].tolist())),
            ammo=i[L.AMMO],
            walking=flags[L.WALKING],
            crouching=f[L.DUCK] >= 0.5,
            airborne=i[L.ON_GROUND] == 0,
            defusing=flags[L.DEFUSING],
            area=i[L.AREA],
            bombsite=L.SITE_NAMES[g[L.SITE]],
            bomb_position=gf[:3].copy(),
            seconds_to_explosion=max(g[L.EXPLODE_TICK] - g[L.TICK], 0) / TICK_RATE,
            events=tuple(events),
            result=result,
        )
        return obs

    def slot(self, name: str) -> int:
        return self.names.index(name)
