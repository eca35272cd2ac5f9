"""One sandbox session: a simulator, its agents and its viser view, run in real time (128 Hz ×
speed) on a thread of its own. Every public method takes the session's lock, so API calls
and the game loop never see each other half-done; a bad request raises before changing
anything."""

from __future__ import annotations

import contextlib
import threading
import time
from collections import deque
from dataclasses import dataclass, field

import numpy as np

from sandbox.agents import SOURCES, AgentSystem
from simulator.api import Observation
from simulator.constants import MAX_PLAYERS_PER_TEAM, TICK_RATE
from simulator.layout import SLOT_NAMES
from simulator.map import Map
from simulator.scenario import (
    PlayerSpec,
    RetakesConfig,
    Scenario,
    ScenarioError,
    nearest_valid_point,
    random_retake,
)
from simulator.sim import Simulator

from ..view.scene import SessionScene, build_frame, local_server
from .clips import ClipStore
from .errors import SessionError
from .human_input import HeldKeys

DRAW_HZ = 30.0
SPEEDS = (0.25, 8.0)
HUMAN_TIMEOUT = 1.0  # s without input before a human player reverts to its agent
MAX_CATCH_UP = 64  # ticks stepped at once before the loop gives up on real time


@dataclass
class Clock:
    speed: float = 1.0
    paused: bool = False
    worst_lag_ms: float = 0.0  # the latest a tick ran behind its real-time schedule
    ticks_run: int = 0
    lags_ms: deque = field(default_factory=lambda: deque(maxlen=1 << 16))  # recent ticks'

    def reset_lag(self) -> None:
        self.worst_lag_ms = 0.0
        self.lags_ms.clear()


@dataclass
class Recording:
    serializer: object
    started_tick: int
    started_wall: float
    last_frame: float
    max_seconds: float


@dataclass
class Human:
    keys: HeldKeys = field(default_factory=HeldKeys)
    previous: str = "rulemove"
    last_input: float = field(default_factory=time.monotonic)
    connected: bool = True
    applied_seq: int = -1  # the latest input sequence number applied in a tick
    applied_at: float = 0.0


class Session:
    def __init__(
        self,
        session_id: str,
        world: Map,
        start: Scenario | RetakesConfig,
        controllers: dict[str, str] | None = None,
        default_controller: str = "mlmove",
        seed: int = 0,
        auto_restart: bool = True,
        clips: ClipStore | None = None,
    ):
        for name in [default_controller, *(controllers or {}).values()]:
            _check_controller(name)
        self.id, self.world, self.seed = session_id, world, seed
        self.lock = threading.RLock()
        self.random_mode = start if isinstance(start, RetakesConfig) else None
        self.default_controller = default_controller
        self.controllers: dict[str, str] = {}
        self._wanted = dict(controllers or {})
        self.humans: dict[str, Human] = {}
        self.clock = Clock()
        self.auto_restart = auto_restart
        self.clips = clips
        self.recording: Recording | None = None
        self.error: str | None = None  # the last failure inside the game loop
        self.kills: list[np.ndarray] = []
        self.sim = Simulator(world)
        self.viser = local_server()
        self.scene = SessionScene(self.viser, world, self._dropped)
        self.scenario = self._scenario_of(start)
        self._start_round(self.scenario)
        self._stop = threading.Event()
        self._ended_at: float | None = None
        self._thread = threading.Thread(
            target=self._loop, name=f"session-{session_id[:6]}", daemon=True
        )
        self._thread.start()

    # --- lifecycle ------------------------------------------------------------------------
    def _scenario_of(self, start) -> Scenario:
        if isinstance(start, RetakesConfig):
            return random_retake(self.world, start, np.random.default_rng(self.seed))
        return start

    def _start_round(self, scenario: Scenario) -> None:
        obs = self.sim.reset(scenario, seed=self.seed)
        names = [n for n, ok in zip(obs.names, obs.present, strict=True) if ok]
        self.controllers = {n: self._wanted.get(n, self.default_controller) for n in names}
        for n in list(self.humans):
            if n not in names:
                del self.humans[n]
        self._rebuild_agents(obs)
        self.kills = []
        self._ended_at = None

    def _rebuild_agents(self, obs: Observation) -> None:
        """New agents for a controller change (their memories restart; the game does not)."""
        self.agents = AgentSystem(self.world, dict(self.controllers), seed=self.seed)
        self.agents.reset(obs)

    def close(self) -> None:
        self._stop.set()
        self._thread.join(timeout=2.0)
        self.viser.stop()

    @property
    def viewer_port(self) -> int:
        return self.viser.get_port()

    # --- the game loop --------------------------------------------------------------------
    def _loop(self) -> None:
        start, done = time.perf_counter(), 0  # real-time schedule since the last (re)start
        last_draw = 0.0
        while not self._stop.is_set():
            now = time.perf_counter()
            with self.lock, self._pause_on_error():
                if self.clock.paused or self.sim.result is not None:
                    self._maybe_restart(now)
                    start, done = time.perf_counter(), 0  # a new round starts on time
                else:
                    due = int((now - start) * TICK_RATE * self.clock.speed)
                    if due - done > MAX_CATCH_UP:  # fell far behind: restart the schedule
                        start, done = now, 0
                        due = 1
                    while done < due and self.sim.result is None:
                        lag = now - (start + done / (TICK_RATE * self.clock.speed))
                        self.clock.worst_lag_ms = max(self.clock.worst_lag_ms, lag * 1e3)
                        self.clock.lags_ms.append(lag * 1e3)
                        self._tick()
                        done += 1
                self._expire_humans()
                if now - last_draw >= 1.0 / DRAW_HZ:
                    self._draw(now)
                    last_draw = now
                wait = start + (done + 1) / (TICK_RATE * self.clock.speed) - time.perf_counter()
            time.sleep(min(max(wait, 0.0005), 0.01))

    @contextlib.contextmanager
    def _pause_on_error(self):
        """A failure inside the game loop pauses the session and is reported in its state,
        instead of silently ending the loop thread."""
        try:
            yield
        except Exception as exc:  # noqa: BLE001 - any failure must keep the loop alive
            self.clock.paused = True
            self.error = f"{type(exc).__name__}: {exc}"

    def _tick(self) -> None:
        obs = self.sim.observe()
        now = time.monotonic()
        for name, human in self.humans.items():
            if human.connected and obs.alive[obs.slot(name)]:
                self.agents.set_human_command(name, human.keys.command())
                human.applied_seq, human.applied_at = human.keys.seq, now
        commands = self.agents.act(obs)
        self.sim.step(commands)
        self.clock.ticks_run += 1
        for e in obs.events:
            if e.kind == "elimination":
                self.kills.append(obs.position[obs.slot(e.source)].copy())

    def _maybe_restart(self, now: float) -> None:
        if self.sim.result is None or not self.auto_restart or self.recording is not None:
            return
        if self._ended_at is None:
            self._ended_at = now
        elif now - self._ended_at > 3.0:
            self.restart(new_random=True)

    def _expire_humans(self) -> None:
        now = time.monotonic()
        for name, human in list(self.humans.items()):
            if not human.connected or now - human.last_input > HUMAN_TIMEOUT:
                self.release(name)

    def _draw(self, now: float) -> None:
        obs = self.sim.peek()
        self.scene.update(
            build_frame(obs, self.agents, self.controllers, self.kills, self._status(obs))
        )
        rec = self.recording
        if rec is not None:
            rec.serializer.insert_sleep(now - rec.last_frame)
            rec.last_frame = now
            if now - rec.started_wall > rec.max_seconds:  # the clip size limit
                self.stop_recording()

    def _status(self, obs: Observation) -> str:
        result = obs.result or self.sim.result
        head = f"**{obs.seconds_to_explosion:4.1f} s** to explosion · site {obs.bombsite}"
        if result is not None:
            head += f" · **{result.winner} win** ({result.reason.replace('_', ' ')})"
        if self.clock.paused:
            head += " · paused"
        if self.recording is not None:
            head += " · ● recording"
        return head

    # --- reading --------------------------------------------------------------------------
    def state(self) -> dict:
        with self.lock:
            obs = self.sim.peek()
            result = self.sim.result
            players = []
            for name in self.controllers:
                s = obs.slot(name)
                players.append(
                    {
                        "name": name,
                        "team": obs.team[s],
                        "controller": self.controllers[name],
                        "alive": bool(obs.alive[s]),
                        "health": float(obs.health[s]),
                        "position": obs.position[s].round(2).tolist(),
                        "yaw": float(obs.yaw[s]),
                        "pitch": float(obs.pitch[s]),
                        "place": self.world.place_of(obs.area[s])[0],
                    }
                )
            return {
                "id": self.id,
                "tick": obs.tick,
                "seconds_to_explosion": obs.seconds_to_explosion,
                "bombsite": obs.bombsite,
                "bomb_position": obs.bomb_position.round(2).tolist(),
                "players": players,
                "result": None if result is None else result.__dict__,
                "speed": self.clock.speed,
                "paused": self.clock.paused,
                "recording": self.recording is not None,
                "worst_tick_lag_ms": self.clock.worst_lag_ms,
                "random_mode": self.random_mode is not None,
                "error": self.error,
            }

    def current_scenario(self) -> Scenario:
        """The live state as a scenario file (living players where they stand now)."""
        with self.lock:
            obs = self.sim.peek()
            players = [
                PlayerSpec(
                    team=obs.team[s],
                    position=tuple(obs.position[s].tolist()),
                    yaw=float((obs.yaw[s] + 180.0) % 360.0 - 180.0),
                    pitch=float(np.clip(obs.pitch[s], -89.0, 89.0)),
                    health=max(int(round(obs.health[s])), 1),
                    armor=int(round(obs.armor[s])),
                    helmet=bool(obs.helmet[s]),
                    weapon=obs.weapon[s],
                    crouching=bool(obs.crouching[s]),
                )
                for s in range(len(obs.names))
                if obs.present[s] and obs.alive[s]
            ]
            return Scenario(
                bombsite=obs.bombsite,
                bomb_position=tuple(obs.bomb_position.tolist()),
                time_left=max(obs.seconds_to_explosion, 1.0),
                players=players,
            )

    # --- controlling ----------------------------------------------------------------------
    def set_clock(self, speed: float | None = None, paused: bool | None = None) -> None:
        if speed is not None and not SPEEDS[0] <= speed <= SPEEDS[1]:
            raise SessionError(f"speed must lie in {SPEEDS[0]}..{SPEEDS[1]}, got {speed}")
        with self.lock:
            if speed is not None:
                self.clock.speed = float(speed)
            if paused is not None:
                self.clock.paused = bool(paused)

    def step(self, ticks: int) -> None:
        """Advance a paused session by whole ticks."""
        with self.lock:
            if not self.clock.paused:
                raise SessionError("single-stepping needs a paused session; pause it first")
            for _ in range(ticks):
                if self.sim.result is not None:
                    break
                self._tick()

    def set_controller(self, name: str, controller: str) -> None:
        _check_controller(controller)
        with self.lock:
            self._player(name)
            if controller == "human":
                raise SessionError("take control through the control websocket, not here")
            self.humans.pop(name, None)
            self.controllers[name] = self._wanted[name] = controller
            self._rebuild_agents(self.sim.peek())

    def take_control(self, name: str) -> Human:
        with self.lock:
            self._player(name)
            human = self.humans.get(name)
            if human is None:
                human = Human(previous=self.controllers[name])
                self.humans[name] = human
                self.controllers[name] = "human"
                self._rebuild_agents(self.sim.peek())
            human.connected, human.last_input = True, time.monotonic()
            return human

    def human_input(self, name: str, message: dict) -> None:
        """Held-key state from the control websocket (validated before it is stored)."""
        keys = HeldKeys.parse(message)
        with self.lock:
            human = self.humans.get(name)
            if human is None:
                raise SessionError(f"{name} is not under human control")
            human.keys.update(keys)
            human.last_input = time.monotonic()

    def release(self, name: str) -> None:
        """Give a human player back to the agent it had."""
        with self.lock:
            human = self.humans.pop(name, None)
            if human is not None and name in self.controllers:
                self.controllers[name] = human.previous
                self._rebuild_agents(self.sim.peek())

    def move_player(
        self, name: str, position=None, yaw=None, pitch=None, health=None
    ) -> np.ndarray:
        """Place a player (snapped to the nav mesh: the nearest valid point when off it) and
        set its view or health; returns where it stands."""
        with self.lock:
            self._player(name)
            changes = {}
            if position is not None:
                p = np.asarray(position, dtype=float)
                if p.shape not in ((2,), (3,)) or not np.isfinite(p).all():
                    raise SessionError(f"position must be 2 or 3 finite numbers, got {position}")
                z = p[2] if p.shape == (3,) else self.sim.peek().position[SLOT_NAMES.index(name), 2]
                changes["position"] = self.world.drop_point(p[:2], z)
                changes["velocity"] = (0.0, 0.0, 0.0)
            for key, value in (("yaw", yaw), ("pitch", pitch), ("health", health)):
                if value is not None:
                    changes[key] = value
            try:
                self.sim.set_state(players={name: changes})
            except (ScenarioError, ValueError) as exc:
                raise SessionError(str(exc)) from exc
            self.agents.reset_player(name, self.sim.peek())
            return self.sim.peek().position[SLOT_NAMES.index(name)].copy()

    def _dropped(self, name: str, point: np.ndarray) -> None:
        """A player dragged in the viewer and dropped (errors only make it stay)."""
        with contextlib.suppress(SessionError):
            self.move_player(name, position=point)

    def restart(self, new_random: bool = False) -> None:
        """Start the round again (in random mode with new_random: a fresh random start)."""
        with self.lock:
            if new_random and self.random_mode is not None:
                self.seed += 1
                self.scenario = self._scenario_of(self.random_mode)
            self._start_round(self.scenario)

    def edit_setup(self, bombsite=None, add_team=None, add_position=None, remove=None) -> None:
        """Structural edits restart the round from the current state with the change made."""
        with self.lock:
            setup = self.current_scenario().model_dump()
            if bombsite is not None:
                if bombsite not in ("A", "B"):
                    raise SessionError(f"bombsite must be A or B, got {bombsite!r}")
                setup["bombsite"], setup["bomb_position"] = bombsite, None
            if remove is not None:
                self._player(remove)
                keep = self._living_names()
                setup["players"] = [
                    p for p, n in zip(setup["players"], keep, strict=True) if n != remove
                ]
                self._wanted.pop(remove, None)
            if add_team is not None:
                setup["players"].append(self._new_player(setup, add_team, add_position))
            try:
                scenario = Scenario.model_validate(setup)
            except ValueError as exc:
                raise SessionError(str(exc)) from exc
            self.scenario, self.random_mode = scenario, None
            self._start_round(scenario)

    def _living_names(self) -> list[str]:
        obs = self.sim.peek()
        return [n for s, n in enumerate(obs.names) if obs.present[s] and obs.alive[s]]

    def _new_player(self, setup: dict, team: str, position) -> dict:
        if team not in ("CT", "T"):
            raise SessionError(f"team must be CT or T, got {team!r}")
        if sum(p["team"] == team for p in setup["players"]) >= MAX_PLAYERS_PER_TEAM:
            raise SessionError(f"{team} already has {MAX_PLAYERS_PER_TEAM} players")
        if position is None:
            spawn = random_retake(
                self.world,
                RetakesConfig(bombsite=setup["bombsite"]),
                np.random.default_rng(len(setup["players"])),
            )
            position = next(p.position for p in spawn.players if p.team == team)
        p = nearest_valid_point(self.world, np.asarray(position, dtype=float))
        return {"team": team, "position": tuple(p.tolist())}

    def _player(self, name: str) -> None:
        if name not in self.controllers:
            raise SessionError(
                f"unknown player {name!r}; players are {', '.join(self.controllers)}"
            )

    # --- clips ----------------------------------------------------------------------------
    def start_recording(self, max_seconds: float) -> None:
        with self.lock:
            if self.recording is not None:
                raise SessionError("already recording; stop the current clip first")
            if self.clips is None:
                raise SessionError("this session has no clip store")
            self.clips.check_room()
            now = time.perf_counter()
            self.recording = Recording(
                self.viser.get_scene_serializer(), self.sim.tick, now, now, max_seconds
            )

    def stop_recording(self) -> dict:
        """End the clip and store it (trace, viser recording, offline page); its metadata."""
        with self.lock:
            rec = self.recording
            if rec is None:
                raise SessionError("not recording")
            self.recording = None
            meta = {
                "session": self.id,
                "start_tick": rec.started_tick,
                "end_tick": self.sim.tick,
                "seconds": (self.sim.tick - rec.started_tick) / TICK_RATE,
                "controllers": dict(self.controllers),
                "scenario": self.scenario.model_dump(mode="json"),
            }
            return self.clips.save(rec.serializer.serialize(), self.sim.trace(), meta)


def _check_controller(name: str) -> None:
    if name not in SOURCES:
        raise SessionError(f"unknown controller {name!r}; available: {', '.join(sorted(SOURCES))}")
