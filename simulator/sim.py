"""The Agent API (dissertation ch. 8): reset, observe, set_state, step, snapshot/restore."""

from __future__ import annotations

import copy
import dataclasses
import warnings
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from simulator.map import Map, load_map

from . import _layout as L
from .api import Command, CommandError, Event, Observation, RoundResult
from .constants import MAX_HEALTH, ROUND_TIME, TICK_RATE
from .games import Games
from .scenario import (
    RetakesConfig,
    Scenario,
    ScenarioError,
    parse_scenario,
    random_retake,
    snap_to_mesh,
)
from .trace import Trace

_SLOT = {name: i for i, name in enumerate(L.SLOT_NAMES)}


@dataclass
class Snapshot:
    arrays: tuple[np.ndarray, ...]
    rng_state: dict
    pending: list[Event]
    log_len: int
    trace_len: int
    meta: dict


class Simulator:
    """One retakes round on de_dust2 at 128 Hz.

    strict: commands for unknown or dead players raise CommandError (else: warn and ignore).
    record: keep a trace of every tick (see trace()).
    """

    def __init__(self, world: Map | None = None, strict: bool = True, record: bool = True):
        self.world = world or load_map()
        self.strict = strict
        self.record = record
        self._games: Games | None = None
        self._pending: list[Event] = []  # since the last observe()
        self._log: list[Event] = []  # since reset
        self._states: list[tuple[np.ndarray, ...]] = []
        self._meta: dict = {}

    # --- starting a round -------------------------------------------------------------------
    def reset(self, start: Scenario | RetakesConfig | dict | None = None, seed: int = 0):
        """Start a round from a scenario (Scenario or its dict) or the retakes random mode
        (RetakesConfig; default 4 CT vs 3 T at a random site). Returns the first observation."""
        rng = np.random.default_rng(seed)
        if start is None or isinstance(start, RetakesConfig):
            scenario = random_retake(self.world, start or RetakesConfig(), rng)
        else:
            scenario = start if isinstance(start, Scenario) else parse_scenario(start)
        games = Games(self.world, 1, rng)
        games.load(0, scenario)
        self._games, self._pending, self._log, self._states = games, [], [], []
        self._meta = {
            "map": "de_dust2",
            "seed": seed,
            "scenario": scenario.model_dump(mode="json"),
            "tick_rate": TICK_RATE,
        }
        self._record()
        return self.observe()

    @property
    def scenario(self) -> Scenario:
        """What the current round started from (the drawn one, in random mode)."""
        return parse_scenario(self._meta["scenario"])

    @property
    def games(self) -> Games:
        if self._games is None:
            raise RuntimeError("call reset() before using the simulator")
        return self._games

    # --- reading ----------------------------------------------------------------------------
    def observe(self) -> Observation:
        """The full state plus the events since the previous observe()."""
        g = self.games
        events, self._pending = self._pending, []
        return Observation.from_arrays(g.pf[0], g.pi[0], g.gf[0], g.gi[0], events, self.result)

    def peek(self) -> Observation:
        """The full state without events; the next observe() still gets them (viewers)."""
        g = self.games
        return Observation.from_arrays(g.pf[0], g.pi[0], g.gf[0], g.gi[0], (), self.result)

    def is_alive(self, name: str) -> bool:
        return name in L.SLOT_NAMES and bool(self.games.pi[0, L.SLOT_NAMES.index(name), L.ALIVE])

    @property
    def tick(self) -> int:
        return int(self.games.gi[0, L.TICK])

    @property
    def result(self) -> RoundResult | None:
        gi = self.games.gi[0]
        if gi[L.OVER] == 0:
            return None
        return RoundResult(
            L.TEAM_NAMES[gi[L.WINNER]], L.REASON_NAMES[gi[L.REASON]], int(gi[L.END_TICK])
        )

    # --- acting -----------------------------------------------------------------------------
    def step(self, commands: Mapping[str, Command | dict] | None = None) -> None:
        """Apply commands (player name -> Command) and advance one tick. Players without a new
        command repeat their previous one. A finished round does not advance."""
        g = self.games
        if commands:
            self._apply_commands(commands)
        if g.gi[0, L.OVER] == 1:
            return
        rows = g.step()
        if len(rows):
            new = [Event.from_row(r) for r in rows]
            self._pending.extend(new)
            self._log.extend(new)
        self._record()

    def run(self, ticks: int, commands: Mapping[str, Command | dict] | None = None) -> None:
        """Step `ticks` times (or until the round ends), holding the given commands."""
        if commands:
            self._apply_commands(commands)
        for _ in range(ticks):
            if self.result is not None:
                break
            self.step()

    def _apply_commands(self, commands: Mapping[str, Command | dict]) -> None:
        g = self.games
        parsed = {}
        for name, value in commands.items():
            problem = self._command_problem(name)
            if problem:
                if self.strict:
                    raise CommandError(problem)
                warnings.warn(f"{problem}; command ignored", stacklevel=3)
                continue
            parsed[_SLOT[name]] = Command.parse(name, value)
        for slot, cmd in parsed.items():  # all parsed before any is applied
            g.cf[0, slot] = (cmd.forward, cmd.side, cmd.yaw_delta, cmd.pitch_delta)
            g.cb[0, slot] = cmd.buttons

    def _command_problem(self, name: str) -> str | None:
        pi = self.games.pi[0]
        slot = _SLOT.get(name)
        if slot is None or not pi[slot, L.PRESENT]:
            present = [n for n, ok in zip(L.SLOT_NAMES, pi[:, L.PRESENT], strict=True) if ok]
            return f"command for unknown player {name!r}; players are {', '.join(present)}"
        if not pi[slot, L.ALIVE]:
            return f"command for dead player {name!r}"
        return None

    # --- editing ----------------------------------------------------------------------------
    def set_state(
        self,
        players: Mapping[str, Mapping] | None = None,
        bomb_position=None,
        time_left: float | None = None,
    ) -> None:
        """Edit the live state (tests, the scenario editor). Per player any of: position (on
        the mesh; snapped to the floor), velocity, yaw, pitch, health (1..100), armor (0..100),
        alive. Everything is validated before anything changes."""
        g = self.games
        pf, pi, gf, gi = (a[0].copy() for a in (g.pf, g.pi, g.gf, g.gi))
        for name, changes in (players or {}).items():
            if name not in L.SLOT_NAMES or not pi[L.SLOT_NAMES.index(name), L.PRESENT]:
                raise ScenarioError(self._command_problem(name) or name)
            _edit_player(
                self.world,
                name,
                pf[L.SLOT_NAMES.index(name)],
                pi[L.SLOT_NAMES.index(name)],
                dict(changes),
            )
        if bomb_position is not None:
            gf[:3] = snap_to_mesh(
                self.world, "bomb_position", _finite("bomb_position", bomb_position, 3)
            )
        if time_left is not None:
            if not 0.0 < float(time_left) <= ROUND_TIME:
                raise ScenarioError(f"time_left must lie in (0, {ROUND_TIME}], got {time_left}")
            gi[L.EXPLODE_TICK] = gi[L.TICK] + round(float(time_left) * TICK_RATE)
        g.pf[0], g.pi[0], g.gf[0], g.gi[0] = pf, pi, gf, gi

    # --- branching --------------------------------------------------------------------------
    def snapshot(self) -> Snapshot:
        g = self.games
        return Snapshot(
            g.copy_arrays(),
            copy.deepcopy(g.rng.bit_generator.state),
            list(self._pending),
            len(self._log),
            len(self._states),
            copy.deepcopy(self._meta),
        )

    def restore(self, snap: Snapshot) -> None:
        g = self.games
        g.set_arrays(snap.arrays)
        g.rng.bit_generator.state = copy.deepcopy(snap.rng_state)
        self._pending = list(snap.pending)
        del self._log[snap.log_len :]
        del self._states[snap.trace_len :]
        self._meta = copy.deepcopy(snap.meta)

    def reseed(self, seed: int) -> None:
        """New random draws from here on (a branch that should not replay the same dice)."""
        self.games.rng.bit_generator.state = np.random.default_rng(seed).bit_generator.state

    # --- traces -----------------------------------------------------------------------------
    def _record(self) -> None:
        if self.record:
            g = self.games
            self._states.append((g.pf[0].copy(), g.pi[0].copy(), g.cf[0].copy(), g.cb[0].copy()))

    def trace(self) -> Trace:
        """Everything recorded since reset: per-tick state and commands, events, result."""
        if not self.record:
            raise RuntimeError("this simulator was created with record=False")
        pf, pi, cf, cb = (np.stack(col) for col in zip(*self._states, strict=True))
        # commands recorded with a state are those applied after it: shift them back one tick
        cf, cb = np.concatenate([cf[1:], cf[-1:]]), np.concatenate([cb[1:], cb[-1:]])
        events = [dataclasses.asdict(e) for e in self._log]
        result = dataclasses.asdict(self.result) if self.result else None
        return Trace(
            meta=dict(self._meta), pf=pf, pi=pi, cf=cf, cb=cb, events=events, result=result
        )


def _edit_player(world: Map, name: str, pf: np.ndarray, pi: np.ndarray, changes: dict) -> None:
    allowed = {"position", "velocity", "yaw", "pitch", "health", "armor", "alive"}
    unknown = set(changes) - allowed
    if unknown:
        raise ScenarioError(
            f"{name}: unknown field(s) {sorted(unknown)}; allowed: {', '.join(sorted(allowed))}"
        )
    if "position" in changes:
        pf[[L.X, L.Y, L.Z]] = snap_to_mesh(
            world, f"{name}.position", _finite(f"{name}.position", changes["position"], 3)
        )
        pi[L.ON_GROUND] = 1
        pi[L.AREA] = world.area_at(pf[[L.X, L.Y, L.Z]])[0]  # observers see the new area at once
    if "velocity" in changes:
        pf[[L.VX, L.VY, L.VZ]] = _finite(f"{name}.velocity", changes["velocity"], 3)
    for key, index, lo, hi in (
        ("yaw", L.YAW, -360, 360),
        ("pitch", L.PITCH, -89, 89),
        ("health", L.HEALTH, 1, MAX_HEALTH),
        ("armor", L.ARMOR, 0, 100),
    ):
        if key in changes:
            value = float(_finite(f"{name}.{key}", changes[key], 1)[0])
            if not lo <= value <= hi:
                raise ScenarioError(f"{name}.{key} must lie in {lo}..{hi}, got {value}")
            pf[index] = value % 360.0 if key == "yaw" else value
    if "alive" in changes:
        pi[L.ALIVE] = int(bool(changes["alive"]))
        if not pi[L.ALIVE]:
            pf[L.HEALTH] = 0.0


def _finite(field: str, value, size: int) -> np.ndarray:
    arr = np.atleast_1d(np.asarray(value, dtype=np.float64)).ravel()
    if arr.size != size or not np.isfinite(arr).all():
        raise ScenarioError(f"{field} must be {size} finite number(s), got {value!r}")
    return arr
