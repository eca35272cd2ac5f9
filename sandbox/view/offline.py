"""Rounds to viser recordings without a browser or real time (the clips of a user study):
play_round plays one, replay_trace draws any recorded round."""

from __future__ import annotations

import numpy as np

from sandbox.agents import AgentSystem
from simulator.constants import SLOT_NAMES, TICK_RATE
from simulator.map import Map
from simulator.sim import Simulator
from simulator.trace import Trace

from .camera import framing
from .guarded import stop_quietly
from .scene import CAMERA_FOV, SCALE, Frame, SessionScene, local_server
from .settings import NO_OVERLAYS

FRAME_TICKS = 4  # 32 frames per second of game time
CLIP_ASPECT = 1.1  # width / height of a study's clip panels
Camera = tuple[np.ndarray, np.ndarray]  # position, look-at point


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


def replay_trace(
    world: Map, trace: Trace, max_seconds: float | None = None, camera: Camera | None = None
) -> bytes:
    """A viser recording of a recorded round (a human's, an imported game's), drawn exactly like
    every other clip (same scene, 32 frames per second, no overlays) so that a study
    participant cannot tell a human's replay from an agent's by its look. Traces at other rates than
    the simulator's (imported games are 16 Hz) are interpolated to the frame times. `camera`
    (from clip_camera): where the viewer starts, else over the whole map."""
    rate = trace.tick_rate
    end = (trace.n_ticks - 1) / rate
    if max_seconds is not None:
        end = min(end, max_seconds - 1e-9)  # play_round stops before tick max_seconds·rate
    frame_ticks = np.arange(0, int(end * TICK_RATE) + 1, FRAME_TICKS)
    frames = trace.at_ticks(frame_ticks * rate / TICK_RATE, TICK_RATE // FRAME_TICKS)
    kills = [
        (e["tick"], trace.positions[e["tick"], SLOT_NAMES.index(e["source"])])
        for e in trace.events
        if e["kind"] == "elimination"
    ]
    server = local_server()
    try:
        scene = SessionScene(server, world, on_drop=lambda *_: None)
        if camera is not None:
            server.initial_camera.position, server.initial_camera.look_at = camera
        serializer = server.get_scene_serializer()
        for k, tick in enumerate(frame_ticks):
            obs = frames.observation(k, world)
            seen = [at for t, at in kills if t * TICK_RATE <= tick * rate]
            scene.update(Frame(obs, NO_OVERLAYS, kills=seen))
            serializer.insert_sleep(FRAME_TICKS / TICK_RATE)
        return serializer.serialize()
    finally:
        stop_quietly(server)


def clip_camera(traces: list[Trace], seconds: float) -> Camera:
    """One starting camera for clips of these rounds (the clips of a study scenario share it,
    so the framing says nothing about who played): over every place a living player stood
    in the first `seconds`."""
    points = []
    for trace in traces:
        rows = slice(0, int(seconds * trace.tick_rate) + 1)
        points.append(trace.positions[rows][trace.alive[rows]][:, :2])
    return framing(np.concatenate(points) * SCALE, CAMERA_FOV, CLIP_ASPECT)
