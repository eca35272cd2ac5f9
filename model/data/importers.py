"""Importers for real games (CSKNOW plant states become scenario files in csknow.py).

- awpy 1.x / ESTA JSON frame dumps become traces: the post-plant frames of each de_dust2
  round, resampled to 16 Hz, in the same format our simulator writes.
- CS2 demos (.dem) are read with demoparser2 and turned into the same rounds → frames shape,
  then into traces the same way.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from simulator.constants import PLAYER_SLOTS, SLOT_NAMES
from simulator.trace import PLAYER_FLOATS, Trace
from simulator.weapons import DEFAULT_WEAPON, WEAPON_NAMES


class InputFormatError(ValueError):
    """An input file of the wrong kind or shape; the message names what is missing."""


# --- awpy 1.x / ESTA JSON frames -> traces -----------------------------------------------------
TRACE_RATE = 16  # Hz: imported frames are resampled to the dataset's sample rate
SIDES = {"ct": "CT", "t": "T"}
AWPY_WEAPONS = {"AK-47": "ak47", "M4A4": "m4a4", "M4A1": "m4a1s", "M4A1-S": "m4a1s"}
REASONS = {
    "BombDefused": "bomb_defused",
    "TargetBombed": "bomb_exploded",
    "CTWin": "offense_eliminated",
    "TerroristsWin": "offense_eliminated",
}


def awpy_to_traces(doc: dict, source: str = "awpy json") -> list[Trace]:
    """One trace per round with a bomb plant: post-plant frames at 16 Hz, players in slots
    CT0-4 / T0-4 by name, kills, shots and damage as events."""
    if not isinstance(doc, dict) or "gameRounds" not in doc:
        raise InputFormatError("not an awpy/ESTA match: no 'gameRounds'")
    if doc.get("mapName") != "de_dust2":
        raise InputFormatError(f"map is {doc.get('mapName')!r}; only de_dust2 is supported")
    rate = int(doc.get("tickRate", 128))
    traces = []
    for rnd in doc["gameRounds"] or []:
        plants = [e for e in rnd.get("bombEvents") or [] if e.get("bombAction") == "plant"]
        frames = [f for f in rnd.get("frames") or [] if plants and f["tick"] >= plants[0]["tick"]]
        if len(frames) < 2:
            continue
        traces.append(_round_trace(rnd, plants[0], frames, rate, source))
    return traces


def _round_trace(rnd: dict, plant: dict, frames: list[dict], rate: int, source: str) -> Trace:
    names = {side: _side_names(frames, side) for side in SIDES}
    slots = {
        (side, n): (0 if side == "ct" else 5) + i
        for side in SIDES
        for i, n in enumerate(names[side])
    }
    ticks = np.array([f["tick"] for f in frames], dtype=float)
    t_out = np.arange(ticks[0], ticks[-1] + 1e-9, rate / TRACE_RATE)
    raw = {k: np.zeros((len(frames), PLAYER_SLOTS)) for k in _FIELDS}
    for k, frame in enumerate(frames):
        for side in SIDES:
            for player in (frame.get(side) or {}).get("players") or []:
                slot = slots.get((side, player["name"]))
                if slot is not None:
                    _read_player(raw, k, slot, player, SIDES[side])
    columns = _resample(raw, ticks, t_out)
    present = np.zeros(PLAYER_SLOTS, bool)
    present[list(slots.values())] = True
    shape = columns["alive"].shape
    columns["present"] = np.broadcast_to(present, shape).astype(np.int64)
    columns["team"] = np.broadcast_to(np.arange(PLAYER_SLOTS) >= 5, shape).astype(np.int64)

    def to_tick(tick: float) -> int:
        return int(round((tick - ticks[0]) * TRACE_RATE / rate))

    by_name = {n: slots[(side, n)] for side, n in slots}
    events = _events(rnd, by_name, to_tick, len(t_out))
    site = plant.get("bombSite") or frames[0].get("bombsite") or "A"
    meta = {
        "map": "de_dust2",
        "tick_rate": TRACE_RATE,
        "source": source,
        "round": rnd.get("roundNum"),
        "scenario": {
            "bombsite": site,
            "time_left": 40.0 - (ticks[0] - plant["tick"]) / rate,
            "bomb_position": [plant.get("playerX"), plant.get("playerY"), plant.get("playerZ")],
        },
    }
    winner = {"CT": "CT", "T": "T"}.get(rnd.get("winningSide"))
    result = (
        {
            "winner": winner,
            "reason": REASONS.get(rnd.get("roundEndReason"), ""),
            "end_tick": len(t_out) - 1,
        }
        if winner
        else None
    )
    return Trace.from_columns(meta, columns, events, result)


def _side_names(frames: list[dict], side: str) -> list[str]:
    """The first five player names of a side, sorted, over all frames."""
    seen = {p["name"] for f in frames for p in (f.get(side) or {}).get("players") or []}
    return sorted(seen)[:5]


_FIELDS = PLAYER_FLOATS[: PLAYER_FLOATS.index("duck") + 1] + (
    "alive", "helmet", "walking", "on_ground", "weapon")  # fmt: skip
_CONTINUOUS = {"x", "y", "z", "vx", "vy", "vz", "health", "armor"}


def _read_player(raw: dict, k: int, slot: int, p: dict, team: str) -> None:
    try:
        values = {
            "x": p["x"],
            "y": p["y"],
            "z": p["z"],
            "vx": p["velocityX"],
            "vy": p["velocityY"],
            "vz": p["velocityZ"],
            "yaw": p["viewX"],
            "pitch": p["viewY"] - 360.0 if p["viewY"] > 180.0 else p["viewY"],
            "health": p["hp"],
            "armor": p["armor"],
            "alive": p["isAlive"],
        }
    except KeyError as exc:
        raise InputFormatError(f"frame player {p.get('name')!r} lacks field {exc}") from exc
    values.update(
        duck=float(p.get("isDucking", False)),
        helmet=p.get("hasHelmet", False),
        walking=p.get("isWalking", False),
        on_ground=not p.get("isAirborne", False),
        weapon=WEAPON_NAMES.index(AWPY_WEAPONS.get(p.get("activeWeapon"), DEFAULT_WEAPON[team])),
    )
    for name, value in values.items():
        raw[name][k, slot] = float(value)


def _resample(raw: dict, ticks: np.ndarray, t_out: np.ndarray) -> dict:
    """Continuous fields interpolate linearly; angles and flags take the latest frame."""
    latest = np.clip(np.searchsorted(ticks, t_out, side="right") - 1, 0, len(ticks) - 1)
    out = {}
    for name, values in raw.items():
        if name in _CONTINUOUS:
            out[name] = np.stack(
                [np.interp(t_out, ticks, values[:, s]) for s in range(values.shape[1])], axis=1
            )
        else:
            out[name] = values[latest]
    for flag in ("alive", "helmet", "walking", "on_ground", "weapon"):
        out[flag] = out[flag].astype(np.int64)
    return out


def _events(rnd: dict, slots: dict, to_tick, n: int) -> list[dict]:
    events = []

    def add(kind, tick, source, target=None, damage=0.0, headshot=False):
        t = to_tick(tick)
        if 0 <= t < n and source in slots:
            events.append(
                {
                    "kind": kind,
                    "tick": t,
                    "source": SLOT_NAMES[slots[source]],
                    "target": SLOT_NAMES[slots[target]] if target in slots else None,
                    "damage": float(damage),
                    "headshot": bool(headshot),
                    "health_after": 0.0,
                }
            )

    for e in rnd.get("weaponFires") or []:
        add("shoot", e["tick"], e.get("playerName"))
    for e in rnd.get("damages") or []:
        add(
            "hurt",
            e["tick"],
            e.get("attackerName"),
            e.get("victimName"),
            e.get("hpDamageTaken", 0.0),
            e.get("hitGroup") == "Head",
        )
    for e in rnd.get("kills") or []:
        add(
            "elimination",
            e["tick"],
            e.get("attackerName"),
            e.get("victimName"),
            0.0,
            e.get("isHeadshot", False),
        )
    return sorted(events, key=lambda e: e["tick"])


# --- CS2 demos through demoparser2 -> the same rounds/frames -> traces -------------------------
DEMO_PROPS = (
    "X",
    "Y",
    "Z",
    "velocity_X",
    "velocity_Y",
    "velocity_Z",
    "yaw",
    "pitch",
    "is_alive",
    "team_num",
    "health",
    "armor_value",
    "has_helmet",
    "ducking",
    "is_walking",
    "is_airborne",
    "active_weapon_name",
)
DEMO_EVENTS = ("bomb_planted", "round_end", "player_death", "weapon_fire", "player_hurt")
DEMO_TICK_RATE = 64
TEAM_NUM = {2: "t", 3: "ct"}
WINNERS = {2: "T", 3: "CT", "T": "T", "CT": "CT"}
DEMO_REASONS = {
    "bomb_defused": "BombDefused",
    "target_bombed": "TargetBombed",
    "ct_win": "CTWin",
    "t_win": "TerroristsWin",
    7: "BombDefused",
    1: "TargetBombed",
}


def read_demo(path: Path) -> tuple[dict, object, dict]:
    """(header, tick table, event tables) of a .dem file, via demoparser2."""
    from demoparser2 import DemoParser

    try:
        parser = DemoParser(str(path))
        header = parser.parse_header()
        ticks = parser.parse_ticks(list(DEMO_PROPS))
        events = {name: parser.parse_event(name) for name in DEMO_EVENTS}
    except Exception as exc:  # the Rust parser raises its own exception types
        raise InputFormatError(f"{path}: demoparser2 could not read it: {exc}") from exc
    return header, ticks, events


def demo_to_traces(
    header: dict, ticks, events: dict, tick_rate: int = DEMO_TICK_RATE, source: str = "cs2 demo"
) -> list[Trace]:
    """Post-plant traces of a demo's de_dust2 rounds from demoparser2's tables (pandas)."""
    if header.get("map_name") != "de_dust2":
        raise InputFormatError(f"map is {header.get('map_name')!r}; only de_dust2 is supported")
    missing = [c for c in ("tick", "name", *DEMO_PROPS) if c not in ticks.columns]
    if missing:
        raise InputFormatError(f"tick table lacks column(s) {missing} (demoparser2 props)")
    doc = {"mapName": "de_dust2", "tickRate": tick_rate, "gameRounds": _demo_rounds(ticks, events)}
    return awpy_to_traces(doc, source=source)


def _rows(table, *columns) -> list[dict]:
    if table is None or len(table) == 0:
        return []
    missing = [c for c in columns if c not in table.columns]
    if missing:
        raise InputFormatError(f"event table lacks column(s) {missing}")
    return table.to_dict("records")


def _demo_rounds(ticks, events: dict) -> list[dict]:
    plants = _rows(events.get("bomb_planted"), "tick", "site")
    ends = sorted(r["tick"] for r in _rows(events.get("round_end"), "tick"))
    end_rows = {r["tick"]: r for r in _rows(events.get("round_end"), "tick")}
    by_tick = {t: g for t, g in ticks.groupby("tick")}
    rounds = []
    for number, plant in enumerate(plants):
        start = plant["tick"]
        end = next((t for t in ends if t > start), max(by_tick))
        frames = [_demo_frame(t, by_tick[t]) for t in sorted(by_tick) if start <= t <= end]
        outcome = end_rows.get(end, {})
        site = plant["site"] if plant["site"] in ("A", "B") else None
        planter = by_tick[start][by_tick[start]["name"] == plant.get("user_name")]
        at = planter[["X", "Y", "Z"]].to_numpy()[0].tolist() if len(planter) else [None] * 3
        rounds.append(
            {
                "roundNum": number,
                "winningSide": WINNERS.get(outcome.get("winner")),
                "roundEndReason": DEMO_REASONS.get(outcome.get("reason")),
                "bombEvents": [
                    {
                        "tick": start,
                        "bombAction": "plant",
                        "bombSite": site,
                        "playerX": at[0],
                        "playerY": at[1],
                        "playerZ": at[2],
                    }
                ],
                "weaponFires": [
                    {"tick": r["tick"], "playerName": r.get("user_name")}
                    for r in _rows(events.get("weapon_fire"), "tick")
                ],
                "damages": [
                    {
                        "tick": r["tick"],
                        "attackerName": r.get("attacker_name"),
                        "victimName": r.get("user_name"),
                        "hpDamageTaken": r.get("dmg_health", 0),
                        "hitGroup": "Head" if r.get("hitgroup") in ("head", 1) else "Body",
                    }
                    for r in _rows(events.get("player_hurt"), "tick")
                ],
                "kills": [
                    {
                        "tick": r["tick"],
                        "attackerName": r.get("attacker_name"),
                        "victimName": r.get("user_name"),
                        "isHeadshot": bool(r.get("headshot")),
                    }
                    for r in _rows(events.get("player_death"), "tick")
                ],
                "frames": frames,
            }
        )
    return rounds


def _demo_frame(tick: int, rows) -> dict:
    frame = {"tick": int(tick), "ct": {"players": []}, "t": {"players": []}}
    for r in rows.to_dict("records"):
        side = TEAM_NUM.get(int(r["team_num"]))
        if side:
            frame[side]["players"].append(
                {
                    "name": r["name"],
                    "x": r["X"],
                    "y": r["Y"],
                    "z": r["Z"],
                    "velocityX": r["velocity_X"],
                    "velocityY": r["velocity_Y"],
                    "velocityZ": r["velocity_Z"],
                    "viewX": r["yaw"],
                    "viewY": r["pitch"],
                    "hp": r["health"],
                    "armor": r["armor_value"],
                    "hasHelmet": r["has_helmet"],
                    "isAlive": r["is_alive"],
                    "isDucking": r["ducking"],
                    "isWalking": r["is_walking"],
                    "isAirborne": r["is_airborne"],
                    "activeWeapon": r["active_weapon_name"],
                }
            )
    return frame
