"""CSKNOW plant states (HDF5) → scenario files, and the split between training and evaluation.

Two column styles exist: the test files (`push_only_test_plant_states`, `test_plant_states`)
name columns "player pos CT 0 x", "alive CT 0", "player view angle CT 0 x"; `plantStates`
names them "ct 0 pos x", "ct 0 alive", "ct 0 view angle x". Health and armor, where present
(the 1430 push-only starts only), are fractions (1.0 = 100 HP); files without them start
every player at 100 / 100 with a helmet, the retakes default.

The 1430 push-only starts are the evaluation states. Most of them also appear in
`test_plant_states` a few ticks apart (players up to ~20 units off), so training pools made from
the other files drop every state that matches an evaluation state (`matches`).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from simulator.constants import MAX_HEALTH
from simulator.files import atomic_write
from simulator.map import Map
from simulator.scenario import POSITION_TOLERANCE, Scenario, nearest_valid_point

from .importers import InputFormatError

TEAMS = ("CT", "T")
MATCH_DISTANCE = 64.0  # units: every player this close to one of the other state's = same state


class PlantStates:
    """The rows of one CSKNOW plant-state file, whatever its column style."""

    def __init__(self, data: dict[str, np.ndarray]):
        self.data = data
        self.test_style = "alive CT 0" in data or "ct 0 alive" not in data
        self.bomb = np.column_stack([self._raw(f"c4 pos {c}") for c in "xyz"])

    def __len__(self) -> int:
        return len(self.bomb)

    def _raw(self, name: str) -> np.ndarray:
        if name not in self.data:
            raise InputFormatError(f"column {name!r} missing (expected CSKNOW plant-state columns)")
        return np.asarray(self.data[name])

    def column(self, field: str, team: str, i: int, suffix: str = "") -> np.ndarray:
        """field: alive, pos, view angle, health, armor, helmet; suffix: x / y / z."""
        if self.test_style:
            name = f"alive {team} {i}" if field == "alive" else f"player {field} {team} {i}"
        else:
            name = f"{team.lower()} {i} {field}"
        return self._raw(f"{name} {suffix}".strip())

    def has(self, field: str) -> bool:
        return self.test_style and f"player {field} CT 0" in self.data

    def alive(self) -> np.ndarray:
        """(rows, 10) bool, slots CT 0-4 then T 0-4."""
        return np.column_stack(
            [self.column("alive", t, i).astype(bool) for t in TEAMS for i in range(5)]
        )

    def playable(self) -> np.ndarray:
        """(rows,) bool: a retake can start (a living CT, who must defuse, and a living T)."""
        alive = self.alive()
        return alive[:, :5].any(axis=1) & alive[:, 5:].any(axis=1)

    def positions(self) -> np.ndarray:
        """(rows, 10, 3) raw positions (NaN for dead players)."""
        pos = np.stack(
            [
                np.column_stack([self.column("pos", t, i, c) for c in "xyz"])
                for t in TEAMS
                for i in range(5)
            ],
            axis=1,
        ).astype(np.float64)
        return np.where(self.alive()[..., None], pos, np.nan)


def read_plant_states(path: Path) -> PlantStates:
    import h5py

    try:
        with h5py.File(path, "r") as f:
            if "data" not in f:
                raise InputFormatError(f"{path}: no 'data' group; not a CSKNOW plant-state file")
            return PlantStates({k: np.asarray(v) for k, v in f["data"].items()})
    except OSError as exc:
        raise InputFormatError(f"{path} is not a readable HDF5 file: {exc}") from exc


def health_points(fraction: np.ndarray, alive: np.ndarray) -> np.ndarray:
    """CSKNOW's health fractions (1.0 = 100) as integer HP, at least 1 for a living player."""
    hp = np.rint(np.asarray(fraction, dtype=np.float64) * MAX_HEALTH).astype(int)
    return np.where(alive, np.clip(hp, 1, MAX_HEALTH), 0)


def armor_points(fraction: np.ndarray) -> np.ndarray:
    return np.clip(np.rint(np.asarray(fraction, dtype=np.float64) * 100), 0, 100).astype(int)


def plant_states_to_scenarios(
    states: PlantStates, world: Map, rows: np.ndarray | None = None
) -> tuple[list[Scenario], dict]:
    """One Scenario per row (the given rows, default all), and counts: players, how many
    positions were snapped onto the nav mesh, and the largest snap distance."""
    rows = np.arange(len(states)) if rows is None else np.asarray(rows)
    alive, pos = states.alive(), states.positions()
    vitals = _vitals(states, alive)
    snapped, moved, players = 0, 0.0, 0
    scenarios = []
    for r in rows:
        specs = []
        for s in np.flatnonzero(alive[r]):
            team, i, raw = TEAMS[s // 5], s % 5, pos[r, s]
            fixed = _on_mesh(world, raw)
            if fixed is not raw:
                snapped += 1
                moved = max(moved, float(np.linalg.norm(fixed - raw)))
            yaw = float(states.column("view angle", team, i, "x")[r])
            pitch = float(states.column("view angle", team, i, "y")[r])
            pitch = pitch - 360.0 if pitch > 180.0 else pitch
            specs.append(
                {
                    "team": team,
                    "position": fixed.tolist(),
                    "yaw": round(((yaw + 180.0) % 360.0) - 180.0, 3),
                    "pitch": round(min(max(pitch, -89.0), 89.0), 3),
                    **{k: v[r, s].item() for k, v in vitals.items()},
                }
            )
        players += len(specs)
        scenarios.append(
            Scenario.model_validate(
                {
                    "bombsite": _site(world, states.bomb[r]),
                    "bomb_position": _on_mesh(world, states.bomb[r]).tolist(),
                    "players": specs,
                }
            )
        )
    return scenarios, {
        "scenarios": len(rows),
        "players": players,
        "snapped": snapped,
        "max_snap_distance": round(moved, 2),
    }


def _vitals(states: PlantStates, alive: np.ndarray) -> dict[str, np.ndarray]:
    """(rows, 10) health, armor and helmet; the retakes default where the file has none."""
    if not states.has("health"):
        return {}

    def per_slot(field):
        return np.column_stack([states.column(field, t, i) for t in TEAMS for i in range(5)])

    return {
        "health": health_points(per_slot("health"), alive),
        "armor": armor_points(per_slot("armor")),
        "helmet": per_slot("helmet").astype(bool),
    }


def matches(states: PlantStates, others: PlantStates, tolerance: float = MATCH_DISTANCE):
    """(rows,) bool: rows that are also a state of `others`: the same number of living players
    per team, and every player within `tolerance` of a same-team player of that state and the
    bomb within `tolerance` too (slot order is ignored)."""
    pos, other_pos = states.positions(), others.positions()
    alive, other_alive = states.alive(), others.alive()
    found = np.zeros(len(states), dtype=bool)
    counts = [alive[:, t * 5 : t * 5 + 5].sum(1) for t in range(2)]
    other_counts = [other_alive[:, t * 5 : t * 5 + 5].sum(1) for t in range(2)]
    for r in range(len(states)):
        same = (other_counts[0] == counts[0][r]) & (other_counts[1] == counts[1][r])
        same &= np.linalg.norm(others.bomb - states.bomb[r], axis=1) <= tolerance
        ok = np.flatnonzero(same)
        for t in range(2):
            mine = pos[r, t * 5 : t * 5 + 5][alive[r, t * 5 : t * 5 + 5]]  # (n, 3)
            theirs = other_pos[ok, t * 5 : t * 5 + 5]  # (m, 5, 3), NaN where dead
            gap = np.linalg.norm(theirs[:, None] - mine[None, :, None], axis=-1)  # (m, n, 5)
            nearest = np.where(np.isnan(gap), np.inf, gap).min(axis=2)
            ok = ok[(nearest <= tolerance).all(axis=1)]
        found[r] = len(ok) > 0
    return found


def write_scenarios(scenarios: list[Scenario], out: Path, prefix: str) -> None:
    for i, s in enumerate(scenarios):
        text = json.dumps(s.model_dump(mode="json")).encode()
        atomic_write(out / f"{prefix}-{i:05d}.json", lambda f, text=text: f.write(text))


def _site(world: Map, bomb: np.ndarray) -> str:
    dist = {s: np.linalg.norm(world.plant_position(s)[:2] - bomb[:2]) for s in ("A", "B")}
    return min(dist, key=dist.get)


def _on_mesh(world: Map, pos: np.ndarray) -> np.ndarray:
    """The position itself when it stands on the mesh, else the nearest valid point."""
    area, floor = world.area_at(pos)[0], world.floor_z(pos)[0]
    if area >= 0 and abs(pos[2] - floor) <= POSITION_TOLERANCE:
        return pos
    return nearest_valid_point(world, pos)
