"""Compiling the simulator's and agents' kernels before the service answers anyone.

Numba compiles a kernel on its first call and keeps it in an on-disk cache. On a fresh machine
(or after a simulator change) that first call takes ~30 s and holds the GIL throughout, so a
session's first tick would stall every request of the service, the first POST /api/sessions
included. Playing a few ticks of a throwaway round with every playable source at start-up moves
that wait to before the server accepts connections; from the cache it costs a few seconds.
"""

from __future__ import annotations

import itertools

from sandbox.agents import AgentSystem, playable_sources
from simulator.map import Map
from simulator.scenario import RetakesConfig
from simulator.sim import Simulator

TICKS = 48  # three 16-tick decisions: every agent's perception, trees and movement have run


def warm_up(world: Map) -> None:
    """Play TICKS ticks of a random retake with the playable sources spread over the players."""
    sim = Simulator(world)
    obs = sim.reset(RetakesConfig(), seed=0)
    present = [n for n, ok in zip(obs.names, obs.present, strict=True) if ok]
    sources = dict(zip(present, itertools.cycle(playable_sources()), strict=False))
    agents = AgentSystem(world, sources, seed=0)
    agents.reset(obs)
    for _ in range(TICKS):
        sim.step(agents.act(sim.observe()))
