"""One sandbox session: a simulator, its agents and its viser view, run in real time (128 Hz ×
speed) by its clock thread. Session owns the round and the players' movement sources and
composes the rest: the clock loop (clock.py), setup edits (editor.py), human takeover
(takeover.py), clip recording (recording.py) and its state as the API reads it (state.py).
Every public method takes the session's lock, so API calls and the game loop never see each
other half-done; a bad request raises before changing anything."""

from __future__ import annotations

import contextlib
import dataclasses
import threading
import time

import numpy as np

from sandbox.agents import AgentSystem
from simulator.api import Observation
from simulator.constants import SLOT_NAMES
from simulator.map import Map
from simulator.scenario import RetakesConfig, Scenario, ScenarioError
from simulator.sim import Simulator

from ..view.process import ViewerProcess
from ..view.scene import Frame, build_frame
from ..view.settings import ViewSettings
from .clips import ClipStore, session_key
from .clock import Clock, GameLoop
from .editor import edited_setup, player_changes
from .errors import SessionError
from .recording import Recorder
from .responses import Kill, SessionState
from .sources import check_source
from .state import live_scenario, session_state
from .takeover import Human, Takeover
from .timeline import Moment, Timeline

RESTART_AFTER = 3.0  # s from a round's end to the next, with auto_restart


class Session:
    def __init__(
        self,
        session_id: str,
        world: Map,
        start: Scenario | RetakesConfig,
        sources: dict[str, str] | None = None,
        default_source: str = "mlmove",
        seed: int = 0,
        auto_restart: bool = True,
        clips: ClipStore | None = None,
        paused: bool = False,
    ):
        for name in [default_source, *(sources or {}).values()]:
            check_source(name)
        self.id, self.world, self.seed = session_id, world, seed
        self.lock = threading.RLock()
        self.closed = False
        self.random_mode = start if isinstance(start, RetakesConfig) else None
        self.default_source = default_source
        self.sources: dict[str, str] = {}  # every player's current source, "human" included
        self._wanted = dict(sources or {})  # asked for per player, kept across rounds
        self.takeover = Takeover(self._switch)
        self.recorder = Recorder(clips)
        self.clock = Clock(paused=paused)
        self.auto_restart = auto_restart
        self.editing = False
        self.kills: list[Kill] = []
        self.view = ViewSettings()
        self.round = 0  # counts the rounds started (the clock restarts its schedule)
        self.timeline = Timeline()
        self.branches = 0  # rewinds that rolled new dice
        self.sim = Simulator(world)
        self._start_round(start)  # a bad start fails here, before any server exists
        # its own process: the ticks share no GIL with it (reachable through the proxy only)
        self.viewer = ViewerProcess(world, self._dropped, self._clicked, f"viewer-{session_id[:6]}")
        self.loop = GameLoop(self, self.clock, name=f"session-{session_id[:6]}")
        self.loop.start()

    # --- the round and its agents -----------------------------------------------------------
    def _start_round(self, start: Scenario | RetakesConfig) -> None:
        """A round from a scenario, or in random mode drawn exactly as Simulator.reset draws
        it for this seed (so the service and the Agent API give the same round)."""
        obs = self.sim.reset(start, seed=self.seed)
        self.round += 1
        self.scenario = self.sim.scenario
        names = [n for n, ok in zip(obs.names, obs.present, strict=True) if ok]
        self.takeover.forget(set(self.takeover.humans) - set(names))
        # a person playing a player keeps it through restarts and edits
        self.sources = {
            n: "human" if n in self.takeover.humans else self._wanted.get(n, self.default_source)
            for n in names
        }
        self.agents = AgentSystem(self.world, dict(self.sources), seed=self.seed)
        self.agents.reset(obs)
        self.kills = []
        self._ended_at: float | None = None
        self.timeline.clear()
        self._remember()

    def _remember(self) -> None:
        self.timeline.add(
            Moment(self.sim.tick, self.sim.snapshot(), self.agents.snapshot(), len(self.kills))
        )

    def _switch(self, name: str, source: str) -> None:
        """Another source for one player mid-round (the other agents play on undisturbed)."""
        if name in self.sources:
            self.sources[name] = source
            self.agents.set_source(name, source, self.sim.peek())

    def close(self) -> None:
        self.closed = True
        self.loop.stop()
        self.viewer.close()

    # --- what the clock loop calls (holding the lock) ---------------------------------------
    def running(self) -> bool:
        return self.sim.result is None

    def tick(self) -> None:
        obs = self.sim.observe()
        self._record_kills(obs)
        self.takeover.apply(obs, self.agents)
        self.sim.step(self.agents.act(obs))
        self.clock.ticks_run += 1
        if self.sim.result is not None:  # no next tick reads the last step's events
            self._record_kills(self.sim.observe())
        if self.timeline.due(self.sim.tick):
            self._remember()

    def _record_kills(self, obs: Observation) -> None:
        for e in obs.events:
            if e.kind == "elimination" and e.target is not None:
                at = obs.position[obs.slot(e.target)].round(1).tolist()  # where it fell
                self.kills.append(Kill(tick=e.tick, killer=e.source, victim=e.target, position=at))

    def waiting(self, now: float) -> None:
        """A finished round restarts on its own (not while a clip records)."""
        if self.running() or not self.auto_restart or self.recorder.active or self.editing:
            return
        if self._ended_at is None:
            self._ended_at = now
        elif now - self._ended_at > RESTART_AFTER:
            self.restart(new_random=True)

    def housekeep(self) -> None:
        self.takeover.expire()

    def frame(self, now: float) -> Frame:
        kills = [np.asarray(k.position) for k in self.kills]
        return build_frame(self.sim.peek(), self.agents, self.sources, kills, self.view)

    def show(self, frame: Frame, now: float) -> None:
        """On the drawing thread: the viewers get the frame, a clip records it. A session that
        nobody watches or records draws nothing: a frame costs the viewer process ~7 ms of
        CPU (a viewer who joins gets the next frame, 1/30 s later)."""
        if not (self.recorder.active or self.viewer.clients):
            return
        self.viewer.draw(frame)
        with self.lock:
            if self.recorder.active and self.recorder.frame(now):  # the clip size limit
                self.stop_recording()

    # --- reading ----------------------------------------------------------------------------
    def state(self) -> SessionState:
        with self.lock:
            return session_state(self)

    def current_scenario(self) -> Scenario:
        """The live state as a scenario file (living players where they stand now, the time
        left on the clock)."""
        with self.lock:
            return live_scenario(self.sim.peek(), self.world)

    def setup(self) -> Scenario:
        """The round's setup: what every restart starts from (a scenario file)."""
        with self.lock:
            return self.scenario

    # --- the clock --------------------------------------------------------------------------
    def set_clock(self, speed: float | None = None, paused: bool | None = None) -> None:
        """Playing while editing starts the setup (edit mode ends)."""
        with self.lock:
            self.clock.set(speed, paused)
            if paused is False:
                self.editing = False

    def step(self, ticks: int) -> None:
        """Advance a paused session by whole ticks."""
        with self.lock:
            if not self.clock.paused:
                raise SessionError("single-stepping needs a paused session; pause it first")
            for _ in range(ticks):
                if not self.running():
                    break
                self.tick()

    def restart(self, new_random: bool = False) -> None:
        """Start the round again (in random mode with new_random: a fresh random start)."""
        with self.lock:
            if new_random and self.random_mode is not None:
                self.seed += 1
                self._start_round(self.random_mode)
            else:
                self._start_round(self.scenario)

    # --- the view ---------------------------------------------------------------------------
    def set_view(self, **changes) -> None:
        """Change what the viewers draw (ViewSettings' fields; None leaves one as it is)."""
        with self.lock:
            given = {k: v for k, v in changes.items() if v is not None}
            if "hidden_enemies" in given:
                given["hidden_enemies"] = frozenset(given["hidden_enemies"])
            self.view = dataclasses.replace(self.view, **given)

    def zoom(self, x: float, y: float, factor: float) -> None:
        """Zoom the viewers about the pointer at (x, y) in [-1, 1] of the view."""
        self.viewer.zoom(x, y, factor)

    def _clicked(self, name: str) -> None:
        """A player clicked in the viewer becomes the selected one."""
        self.set_view(selected=name)

    # --- the timeline -----------------------------------------------------------------------
    def rewind(self, tick: int, reseed: bool = True) -> None:
        """Go back to the moment of this round at or before a tick, paused; with reseed the
        round then plays on with new dice (a branch), else it replays as it went."""
        with self.lock:
            if self.recorder.active:
                raise SessionError("stop the recording before rewinding (a clip is one take)")
            if tick > self.sim.tick:
                raise SessionError(f"tick {tick} has not happened yet (now: tick {self.sim.tick})")
            moment = self.timeline.at(tick)
            self.sim.restore(moment.sim)
            self.agents = moment.agents.thaw()
            for name, source in self.sources.items():  # who plays whom is as it is now
                if self.agents.assignment[name][1] != source:
                    self.agents.set_source(name, source, self.sim.peek())
            self.kills = self.kills[: moment.kills]
            self.timeline.cut_after(moment.tick)
            self._ended_at = None
            if reseed:
                self.branches += 1
                self.sim.reseed(hash((self.seed, self.branches, 0)) & 0x7FFFFFFF)
                self.agents.reseed(hash((self.seed, self.branches, 1)) & 0x7FFFFFFF)
            self.clock.set(paused=True)

    # --- movement sources and human takeover ------------------------------------------------
    def set_source(self, name: str, source: str) -> None:
        check_source(source)
        with self.lock:
            self._player(name)
            if source == "human":
                raise SessionError("take control through the control websocket, not here")
            self.takeover.forget([name])
            self._wanted[name] = source
            self._switch(name, source)

    def take_control(self, name: str, socket: bool = False) -> Human:
        with self.lock:
            self._player(name)
            return self.takeover.take(name, self.sources[name], socket)

    def controls(self, name: str, human: Human) -> bool:
        """Whether this takeover still plays the player (not after the session closed, the
        player left or got another source)."""
        return not self.closed and self.takeover.humans.get(name) is human

    def release(self, name: str) -> None:
        """Give a human player back to the source it had."""
        with self.lock:
            self.takeover.release(name)

    # --- editing ----------------------------------------------------------------------------
    def set_editing(self, editing: bool) -> None:
        """Edit mode: the round waits at the setup's first tick, paused, and every edit changes
        the setup; leaving it ("Start") plays the setup from there."""
        with self.lock:
            if editing:
                self._start_round(self.scenario)
                self.random_mode = None
            self.editing = editing
            self.clock.set(paused=editing)

    def move_player(
        self, name: str, position=None, yaw=None, pitch=None, health=None
    ) -> np.ndarray:
        """Place a player (snapped to the nav mesh: the nearest valid point when off it) and
        set its view or health, in the live round or, while editing, in the setup; returns
        where it stands."""
        with self.lock:
            self._player(name)
            changes = player_changes(
                self.world, self.sim.peek(), name, position, yaw, pitch, health
            )
            try:
                self.sim.set_state(players={name: changes})
            except (ScenarioError, ValueError) as exc:
                raise SessionError(str(exc)) from exc
            slot = SLOT_NAMES.index(name)
            if self.editing:
                obs = self.sim.peek()  # the setup's first tick: everyone alive, in slot order
                spec = live_scenario(obs, self.world).players[int(obs.present[:slot].sum())]
                fields = {k: getattr(spec, k) for k in ("position", "yaw", "pitch", "health")}
                self._start_round(edited_setup(self.world, self.scenario, player=(name, fields)))
            else:
                self.agents.reset_player(name, self.sim.peek())
            return self.sim.peek().position[slot].copy()

    def _dropped(self, name: str, point: np.ndarray) -> None:
        """A player dragged in the viewer and dropped (errors only make it stay)."""
        with contextlib.suppress(SessionError):
            self.move_player(name, position=point)

    def edit_setup(
        self, bombsite=None, add_team=None, add_position=None, remove=None, time_left=None
    ) -> None:
        """Edits of the setup (the round's start, every player in it, its full time), after
        which the round starts again from the edited setup (paused while editing)."""
        with self.lock:
            if remove is not None:
                self._player(remove)
            scenario = edited_setup(
                self.world, self.scenario, bombsite, add_team, add_position, remove, time_left
            )
            self._start_round(scenario)  # nothing changes unless the edited round starts
            self._wanted.pop(remove, None)
            self.random_mode = None

    def _player(self, name: str) -> None:
        if name not in self.sources:
            raise SessionError(f"unknown player {name!r}; players are {', '.join(self.sources)}")

    # --- clips ------------------------------------------------------------------------------
    def start_recording(self, max_seconds: float) -> None:
        with self.lock:
            self.recorder.start(
                self.viewer.new_recording, self.sim.tick, time.perf_counter(), max_seconds
            )

    def stop_recording(self) -> dict:
        """End the clip and store it (trace, viser recording, offline page); its metadata."""
        with self.lock:
            meta = {
                "session": session_key(self.id),
                "sources": dict(self.sources),
                "scenario": self.scenario.model_dump(mode="json"),
            }
            return self.recorder.stop(self.sim.tick, self.sim.trace, meta)
