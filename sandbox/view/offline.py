"""Rounds to viser recordings without a browser or real time (the clips of a user study):
play_round plays one, replay_trace draws any recorded round."""

from __future__ import annotations

import contextlib
import io

import numpy as np

from sandbox.agents import AgentSystem
from simulator import layout as L
from simulator.api import Observation
from simulator.constants import TICK_RATE
from simulator.map import Map
from simulator.sim import Simulator
from simulator.trace import Trace

from .scene import Frame, SessionScene, local_server

FRAME_TICKS = 4  # 32 frames per second of game time


def play_round(
    world: Map, start, default_source: str, seed: int = 0, max_seconds: float = 40.0
) -> Trace:
    """The trace of one round from a scenario with every player on one movement source (to
    be drawn by replay_trace, like any recorded round)."""
    sim = Simulator(world)
    obs = sim.reset(start, seed=seed)
    agents = AgentSystem(world, default_source=default_source, seed=seed)
    agents.reset(obs)
    while sim.result is None and sim.tick < max_seconds * TICK_RATE:
        sim.step(agents.act(sim.observe()))
    return sim.trace()


def replay_trace(world: Map, trace: Trace, max_seconds: float | None = None) -> bytes:
    """A viser recording of a recorded round (a human's, an imported game's), drawn exactly like
    every other clip (same scene, 32 frames per second, no overlays) so that a study
    participant cannot tell a human's replay from an agent's by its look. Traces at other rates than
    the simulator's (imported games are 16 Hz) are interpolated to the frame times."""
    rate = trace.meta.get("tick_rate", TICK_RATE)
    end = (trace.n_ticks - 1) / rate
    if max_seconds is not None:
        end = min(end, max_seconds - 1e-9)  # play_round stops before tick max_seconds·rate
    frame_ticks = np.arange(0, int(end * TICK_RATE) + 1, FRAME_TICKS)
    pf, pi = _resample(trace, frame_ticks * rate / TICK_RATE)
    start = trace.meta["scenario"]
    gf = _bomb_position(world, start)
    gi = np.zeros(L.NGI, dtype=np.int64)
    gi[L.SITE] = L.SITE_NAMES.index(start["bombsite"])
    gi[L.EXPLODE_TICK] = round(start["time_left"] * TICK_RATE)
    kills = [
        (e["tick"], trace.positions[e["tick"], L.SLOT_NAMES.index(e["source"])])
        for e in trace.events
        if e["kind"] == "elimination"
    ]
    with contextlib.redirect_stdout(io.StringIO()):  # viser's stop notice
        server = local_server()
        try:
            scene = SessionScene(server, world, on_drop=lambda *_: None)
            scene.overlay_team.value = "none"
            serializer = server.get_scene_serializer()
            for k, tick in enumerate(frame_ticks):
                gi[L.TICK] = tick
                obs = Observation.from_arrays(pf[k], pi[k], gf, gi, (), None)
                seen = [at for t, at in kills if t * TICK_RATE <= tick * rate]
                status = f"**{obs.seconds_to_explosion:4.1f} s** to explosion"
                scene.update(Frame(obs, {}, {}, {}, {}, {}, seen, status))
                serializer.insert_sleep(FRAME_TICKS / TICK_RATE)
            return serializer.serialize()
        finally:
            server.stop()


def _resample(trace: Trace, at: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Player floats linearly interpolated at fractional trace ticks `at` (yaw the short way
    round), ints from the tick before."""
    last = trace.n_ticks - 1
    i = np.minimum(np.floor(at).astype(np.int64), last)
    j = np.minimum(i + 1, last)
    w = (at - i)[:, None, None]
    pf = trace.pf.copy()
    pf[:, :, L.YAW] = np.unwrap(pf[:, :, L.YAW], period=360.0, axis=0)
    return pf[i] * (1.0 - w) + pf[j] * w, trace.pi[i]


def _bomb_position(world: Map, start: dict) -> np.ndarray:
    """The scenario's bomb, or the site's plant position where the trace does not say."""
    bomb = start.get("bomb_position")
    if bomb is None or None in bomb:
        return world.plant_position(start["bombsite"])
    return np.asarray(bomb, dtype=np.float64)
