"""Round traces: per-tick columnar player state and commands, events and result, as Parquet."""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

from . import layout as L
from .files import atomic_write

TRACE_SCHEMA = 1
_META_KEY = b"mlmove.trace"

# column name -> (array, index) of the packed layout; one row per (tick, slot)
PLAYER_FLOATS = (
    "x",
    "y",
    "z",
    "vx",
    "vy",
    "vz",
    "yaw",
    "pitch",
    "health",
    "armor",
    "duck",
    "punch_pitch",
    "punch_yaw",
    "fire_inaccuracy",
    "next_fire",
    "reload_left",
    "defuse_left",
)
PLAYER_INTS = (
    "present",
    "alive",
    "team",
    "helmet",
    "kit",
    "weapon",
    "ammo",
    "on_ground",
    "walking",
    "defusing",
    "area",
    "prev_buttons",
    "spray",
)
COMMAND_FLOATS = ("forward", "side", "yaw_delta", "pitch_delta")
COMMAND_INTS = ("buttons",)
assert len(PLAYER_FLOATS) == L.NPF and len(PLAYER_INTS) == L.NPI and len(COMMAND_FLOATS) == L.NCF


class TraceError(ValueError):
    """A file that is not a complete trace of this schema."""


@dataclass
class Trace:
    """states: (T, 10, NPF) floats and (T, 10, NPI) ints at ticks 0..T-1; commands[t] is what
    was applied from tick t to t+1 (the last row repeats the held command)."""

    meta: dict
    pf: np.ndarray
    pi: np.ndarray
    cf: np.ndarray
    cb: np.ndarray
    events: list[dict] = field(default_factory=list)
    result: dict | None = None

    @property
    def n_ticks(self) -> int:
        return self.pf.shape[0]

    @property
    def positions(self) -> np.ndarray:
        return self.pf[:, :, L.X : L.Z + 1]

    def column(self, name: str) -> np.ndarray:
        """(T, 10) values of one named column."""
        for names, arr in (
            (PLAYER_FLOATS, self.pf),
            (PLAYER_INTS, self.pi),
            (COMMAND_FLOATS, self.cf),
        ):
            if name in names:
                return arr[:, :, names.index(name)]
        if name == "buttons":
            return self.cb
        raise KeyError(f"unknown trace column {name!r}")

    @classmethod
    def from_columns(
        cls, meta: dict, columns: dict[str, np.ndarray], events: list[dict], result: dict | None
    ) -> Trace:
        """A trace from named (T, 10) player columns (PLAYER_FLOATS / PLAYER_INTS names; any
        left out are zero); commands are zero. How imported games become traces."""
        unknown = set(columns) - set(PLAYER_FLOATS) - set(PLAYER_INTS)
        if unknown:
            raise TraceError(f"unknown trace column(s) {sorted(unknown)}")
        t, p = next(iter(columns.values())).shape
        pf = np.zeros((t, p, L.NPF))
        pi = np.zeros((t, p, L.NPI), dtype=np.int64)
        for name, values in columns.items():
            if name in PLAYER_FLOATS:
                pf[:, :, PLAYER_FLOATS.index(name)] = values
            else:
                pi[:, :, PLAYER_INTS.index(name)] = values
        return cls(
            meta=meta,
            pf=pf,
            pi=pi,
            cf=np.zeros((t, p, L.NCF)),
            cb=np.zeros((t, p), dtype=np.int64),
            events=events,
            result=result,
        )

    def save(self, path: Path) -> None:
        """Write atomically: a temporary file in the same folder, then rename."""
        path = Path(path)
        t, p = self.pf.shape[:2]
        cols = {"tick": np.repeat(np.arange(t), p), "slot": np.tile(np.arange(p), t)}
        for names, arr in (
            (PLAYER_FLOATS, self.pf),
            (PLAYER_INTS, self.pi),
            (COMMAND_FLOATS, self.cf),
        ):
            cols.update({n: arr[:, :, i].ravel() for i, n in enumerate(names)})
        cols["buttons"] = self.cb.ravel()
        table = pa.table(cols)
        info = {
            "schema": TRACE_SCHEMA,
            "meta": self.meta,
            "events": self.events,
            "result": self.result,
            "ticks": t,
            "slots": p,
        }
        table = table.replace_schema_metadata({_META_KEY: json.dumps(info).encode()})
        atomic_write(path, lambda f: pq.write_table(table, f, compression="zstd"))

    @classmethod
    def load(cls, path: Path) -> Trace:
        try:
            table = pq.read_table(path)
        except (OSError, pa.ArrowException) as exc:
            raise TraceError(f"{path} is not a readable Parquet trace: {exc}") from exc
        raw = (table.schema.metadata or {}).get(_META_KEY)
        if raw is None:
            raise TraceError(f"{path} is Parquet but not an MLMove trace (no trace metadata)")
        info = json.loads(raw)
        if info.get("schema") != TRACE_SCHEMA:
            raise TraceError(
                f"{path} has trace schema {info.get('schema')}; this code reads {TRACE_SCHEMA}"
            )
        t, p = info["ticks"], info["slots"]
        needed = ["tick", "slot", *PLAYER_FLOATS, *PLAYER_INTS, *COMMAND_FLOATS, *COMMAND_INTS]
        missing = [c for c in needed if c not in table.column_names]
        if missing or table.num_rows != t * p:
            raise TraceError(
                f"{path} is incomplete: {table.num_rows} rows for {t}×{p}, "
                f"missing columns {missing}"
            )

        def stack(names, dtype):
            cols = [table.column(n).to_numpy().astype(dtype) for n in names]
            return np.stack(cols, axis=-1).reshape(t, p, len(names))

        return cls(
            meta=info["meta"],
            pf=stack(PLAYER_FLOATS, np.float64),
            pi=stack(PLAYER_INTS, np.int64),
            cf=stack(COMMAND_FLOATS, np.float64),
            cb=stack(COMMAND_INTS, np.int64)[:, :, 0],
            events=info["events"],
            result=info["result"],
        )
