"""Importers for real games: CSKNOW plant-state HDF5 files become scenario files.

(The demo and JSON-frame importers, which write traces, are still to come.)
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from simulator.map import Map
from simulator.scenario import POSITION_TOLERANCE, Scenario, nearest_valid_point

TEAMS = ("CT", "T")


class InputFormatError(ValueError):
    """An input file of the wrong kind or shape; the message names what is missing."""


def _column(data, name: str) -> np.ndarray:
    if name not in data:
        raise InputFormatError(f"column {name!r} missing (expected CSKNOW plant-state columns)")
    return np.asarray(data[name])


def read_plant_states(path: Path) -> dict[str, np.ndarray]:
    import h5py

    try:
        with h5py.File(path, "r") as f:
            if "data" not in f:
                raise InputFormatError(f"{path}: no 'data' group; not a CSKNOW plant-state file")
            return {k: np.asarray(v) for k, v in f["data"].items()}
    except OSError as exc:
        raise InputFormatError(f"{path} is not a readable HDF5 file: {exc}") from exc


def plant_states_to_scenarios(data: dict[str, np.ndarray], world: Map) -> tuple[list, dict]:
    """One Scenario per row, and counts: players, how many positions were snapped onto the
    nav mesh, and the largest snap distance."""
    bomb = np.column_stack([_column(data, f"c4 pos {c}") for c in "xyz"])
    rows = len(bomb)
    snapped, moved, players = 0, 0.0, 0
    scenarios = []
    for r in range(rows):
        site = _site(world, bomb[r])
        specs = []
        for team in TEAMS:
            for i in range(5):
                if not bool(_column(data, f"alive {team} {i}")[r]):
                    continue
                pos = np.array([_column(data, f"player pos {team} {i} {c}")[r] for c in "xyz"])
                fixed = _on_mesh(world, pos)
                if fixed is not pos:
                    snapped += 1
                    moved = max(moved, float(np.linalg.norm(fixed - pos)))
                yaw = float(_column(data, f"player view angle {team} {i} x")[r])
                pitch = float(_column(data, f"player view angle {team} {i} y")[r])
                pitch = pitch - 360.0 if pitch > 180.0 else pitch
                specs.append(
                    {
                        "team": team,
                        "position": fixed.tolist(),
                        "yaw": round(((yaw + 180.0) % 360.0) - 180.0, 3),
                        "pitch": round(min(max(pitch, -89.0), 89.0), 3),
                        "health": int(
                            np.clip(_column(data, f"player health {team} {i}")[r], 1, 100)
                        ),
                        "armor": int(np.clip(_column(data, f"player armor {team} {i}")[r], 0, 100)),
                        "helmet": bool(_column(data, f"player helmet {team} {i}")[r]),
                    }
                )
        players += len(specs)
        bomb_at = _on_mesh(world, bomb[r])
        scenarios.append(
            Scenario.model_validate(
                {"bombsite": site, "bomb_position": bomb_at.tolist(), "players": specs}
            )
        )
    return scenarios, {
        "scenarios": rows,
        "players": players,
        "snapped": snapped,
        "max_snap_distance": round(moved, 2),
    }


def write_scenarios(scenarios: list[Scenario], out: Path, prefix: str) -> None:
    out.mkdir(parents=True, exist_ok=True)
    for i, s in enumerate(scenarios):
        path = out / f"{prefix}-{i:05d}.json"
        tmp = path.with_suffix(".json.tmp")
        tmp.write_text(json.dumps(s.model_dump(mode="json")))
        tmp.replace(path)  # never a half-written scenario file


def _site(world: Map, bomb: np.ndarray) -> str:
    dist = {s: np.linalg.norm(world.plant_position(s)[:2] - bomb[:2]) for s in ("A", "B")}
    return min(dist, key=dist.get)


def _on_mesh(world: Map, pos: np.ndarray) -> np.ndarray:
    """The position itself when it stands on the mesh, else the nearest valid point."""
    area, floor = world.area_at(pos)[0], world.floor_z(pos)[0]
    if area >= 0 and abs(pos[2] - floor) <= POSITION_TOLERANCE:
        return pos
    return nearest_valid_point(world, pos)
