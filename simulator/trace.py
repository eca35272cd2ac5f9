"""Round traces: per-tick columnar player state and commands, events and result, as Parquet."""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

from . import _layout as L
from .api import Observation
from .constants import ROUND_TIME, TICK_RATE
from .files import atomic_write
from .map import Map
from .scenario import ScenarioError, snap_to_mesh

TRACE_SCHEMA = 1
_META_KEY = b"mlmove.trace"

PLAYER_FLOATS, PLAYER_INTS, COMMAND_FLOATS = L.PLAYER_FLOATS, L.PLAYER_INTS, L.COMMAND_FLOATS
COMMAND_INTS = ("buttons",)


class TraceError(ValueError):
    """A file that is not a complete trace of this schema."""


@dataclass(frozen=True)
class RoundStart:
    """What every trace records of its round's start (imported games record no players)."""

    bombsite: str
    time_left: float  # seconds to the explosion at the first tick
    bomb_position: np.ndarray | None  # None: not recorded (the site's plant position)

    def bomb(self, world: Map) -> np.ndarray:
        """The bomb as the simulator places it: the recorded position on its floor (one off
        our mesh stays as recorded), else the site's plant position."""
        given = self.bomb_position
        point = world.plant_position(self.bombsite) if given is None else given
        try:
            return snap_to_mesh(world, "bomb_position", point)
        except ScenarioError:
            return np.asarray(point, dtype=np.float64)


@dataclass
class Trace:
    """A recorded round, per tick and player slot (10 slots, SLOT_NAMES): the named player
    columns (PLAYER_FLOATS, PLAYER_INTS; read them with the properties or column()), the
    commands (commands[t] was applied from tick t to t+1, the last row repeats the held one),
    events and result. `meta` holds the tick rate, the start (read it as `start`) and where the
    round came from. The arrays are the simulator's packed layout; outside the simulator use
    the names."""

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
    def tick_rate(self) -> int:
        """Ticks per second; imported games may be recorded at a lower rate than ours."""
        return int(self.meta.get("tick_rate", TICK_RATE))

    @property
    def positions(self) -> np.ndarray:
        """(T, 10, 3) feet positions."""
        return self.pf[:, :, L.X : L.Z + 1]

    @property
    def velocities(self) -> np.ndarray:
        """(T, 10, 3)."""
        return self.pf[:, :, L.VX : L.VZ + 1]

    @property
    def alive(self) -> np.ndarray:
        """(T, 10) bool: a player in the round and alive."""
        return (self.pi[:, :, L.ALIVE] == 1) & (self.pi[:, :, L.PRESENT] == 1)

    @property
    def present(self) -> np.ndarray:
        """(10,) bool: the slots with a player (fixed for the round)."""
        return self.pi[0, :, L.PRESENT] == 1

    @property
    def teams(self) -> np.ndarray:
        """(10,) team index of each slot, 0 = CT (offense), 1 = T (fixed for the round)."""
        return self.pi[0, :, L.TEAM]

    @property
    def start(self) -> RoundStart:
        try:
            start = self.meta["scenario"]
            bomb = start.get("bomb_position")
            bomb = None if bomb is None or None in bomb else np.asarray(bomb, dtype=np.float64)
            if bomb is not None and not (bomb.shape == (3,) and np.isfinite(bomb).all()):
                raise ValueError(f"bomb_position {start['bomb_position']!r} is not three numbers")
            return RoundStart(
                str(start["bombsite"]), float(start.get("time_left", ROUND_TIME)), bomb
            )
        except (KeyError, TypeError, ValueError, AttributeError) as exc:
            raise TraceError(
                f"trace metadata lacks the round start (bombsite, time left, bomb): {exc!r}"
            ) from exc

    def at_ticks(self, at: np.ndarray, rate: int) -> Trace:
        """The round at fractional ticks `at`, as a `rate` Hz trace (no events or result):
        floats linearly interpolated (yaw the short way round), ints and commands from the
        tick before."""
        last = self.n_ticks - 1
        i = np.minimum(np.floor(at).astype(np.int64), last)
        j = np.minimum(i + 1, last)
        w = (at - i)[:, None, None]
        pf = self.pf.copy()
        pf[:, :, L.YAW] = np.unwrap(pf[:, :, L.YAW], period=360.0, axis=0)
        pf = pf[i] * (1.0 - w) + pf[j] * w
        return Trace({**self.meta, "tick_rate": rate}, pf, self.pi[i], self.cf[i], self.cb[i])

    def observation(self, row: int, world: Map) -> Observation:
        """The game at one row as the simulator shows it (no events), to draw recorded
        rounds."""
        start = self.start
        gi = np.zeros(L.NGI, dtype=np.int64)
        gi[L.TICK] = round(row * TICK_RATE / self.tick_rate)
        gi[L.SITE] = L.SITE_NAMES.index(start.bombsite)
        gi[L.EXPLODE_TICK] = round(start.time_left * TICK_RATE)
        return Observation.from_arrays(self.pf[row], self.pi[row], start.bomb(world), gi, (), None)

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
        info = _trace_info(path, table.schema)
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


def check_trace(path: Path) -> None:
    """That a file is a whole MLMove trace, from its footer alone (a truncated or foreign file
    is a TraceError naming it) without reading the rows."""
    try:
        schema = pq.read_schema(path)
    except (OSError, pa.ArrowException) as exc:
        raise TraceError(f"{path} is not a readable Parquet trace: {exc}") from exc
    _trace_info(path, schema)


def _trace_info(path: Path, schema: pa.Schema) -> dict:
    raw = (schema.metadata or {}).get(_META_KEY)
    if raw is None:
        raise TraceError(f"{path} is Parquet but not an MLMove trace (no trace metadata)")
    info = json.loads(raw)
    if info.get("schema") != TRACE_SCHEMA:
        raise TraceError(
            f"{path} has trace schema {info.get('schema')}; this code reads {TRACE_SCHEMA}"
        )
    return info
