"""The agent stack and data generation, and the behaviour fingerprint of traces."""

from __future__ import annotations

import time

import numba
import numpy as np

from simulator.map import load_map

from .world import retake_5v5


def bench_agents(seed: int = 0, rounds: int = 3, source: str = "rulemove") -> dict[str, float]:
    """The whole agent stack except the learned model (perception, team coordinators,
    behaviour trees, aim and fire, movement policies every 16 ticks) for 10 players, timed
    around AgentSystem.act over full 5 v 5 rounds, one thread."""
    from sandbox.agents import AgentSystem
    from simulator.sim import Simulator

    numba.set_num_threads(1)
    world = load_map()
    sim = Simulator(world, record=False)
    agent_s = sim_s = 0.0
    ticks = 0
    for r in range(rounds + 1):  # round 0 warms up (compiles, fills caches)
        obs = sim.reset(retake_5v5(world, seed + r), seed=seed + r)
        agents = AgentSystem(world, default_source=source, seed=seed + r)
        agents.reset(obs)
        while sim.result is None:
            t0 = time.perf_counter()
            commands = agents.act(sim.observe())
            t1 = time.perf_counter()
            sim.step(commands)
            t2 = time.perf_counter()
            if r:
                agent_s, sim_s, ticks = agent_s + t1 - t0, sim_s + t2 - t1, ticks + 1
    return {
        "ms_per_tick": agent_s / ticks * 1e3,
        "sim_ms_per_tick": sim_s / ticks * 1e3,
        "ticks": ticks,
        "rounds": rounds,
        "players": 10,
        "source": source,
        "threads": 1,
    }


def bench_data(rounds: int = 6, seed: int = 0) -> dict[str, float]:
    """Demonstrator self-play on both teams plus curation, one process on one core."""
    from model.data.curate import curate
    from sandbox.data.generate import play_round

    numba.set_num_threads(1)
    world = load_map()
    play_round("warm-up", retake_5v5(world, seed), ("default", "default"))
    game_s = wall_s = 0.0
    samples = 0
    for r in range(rounds):
        t0 = time.perf_counter()
        sim, _ = play_round(f"bench-{r}", retake_5v5(world, seed + r), ("default", "default"))
        samples += len(curate(sim.trace(), world))
        wall_s += time.perf_counter() - t0
        game_s += sim.tick / 128
    return {
        "game_seconds_per_wall_second_per_core": game_s / wall_s,
        "samples_per_wall_second": samples / wall_s,
        "rounds": rounds,
        "game_seconds": game_s,
        "players": 10,
    }


def _digest(*parts) -> str:
    import hashlib
    import json

    h = hashlib.sha256()
    for part in parts:
        data = part.tobytes() if isinstance(part, np.ndarray) else json.dumps(part, sort_keys=True)
        h.update(data if isinstance(data, bytes) else data.encode())
    return h.hexdigest()[:16]


def bench_traces(rounds: int = 2, max_seconds: float = 15.0) -> dict:
    """Behaviour fingerprint: sha256 of the full trace (states, commands, events, result) of
    `rounds` seeded 5 v 5 rounds per movement source, cut at `max_seconds`, and of the
    samples curated from each. Equal hashes before and after a refactor = same behaviour."""
    from model.data.curate import curate
    from sandbox.agents import playable_sources
    from sandbox.data.generate import new_round, run_round
    from simulator.constants import TICK_RATE

    numba.set_num_threads(1)
    world = load_map()
    out: dict[str, dict[str, str]] = {}
    for source in playable_sources():
        for r in range(rounds):
            sim, agents = new_round(f"hash-{r}", retake_5v5(world, r), source, {})
            run_round(sim, agents, max_ticks=max_seconds * TICK_RATE)
            trace = sim.trace()
            s = curate(trace, world)
            out.setdefault(source, {})[f"round{r}"] = _digest(
                trace.pf, trace.pi, trace.cf, trace.cb, trace.events, trace.result, trace.meta
            )
            out[source][f"round{r}_samples"] = _digest(s.raw, s.labels, s.alive, s.tick)
    out["eval_runner"] = _eval_runner_hashes(world, max_seconds)
    return {"hashes": out, "rounds": rounds, "max_seconds": max_seconds}


def _eval_runner_hashes(world, max_seconds: float) -> dict[str, str]:
    """The evaluation's lockstep path (batched model queries) on the bundled scenarios."""
    import tempfile
    from pathlib import Path

    from sandbox.agents import playable_sources
    from sandbox.eval.agents import AgentConfig
    from sandbox.eval.runner import RoundTask, play_group
    from simulator.constants import TICK_RATE
    from simulator.scenario import bundled_scenarios
    from simulator.trace import Trace

    with tempfile.TemporaryDirectory() as tmp:
        tasks = [
            RoundTask(
                AgentConfig(source, source),
                0,
                path,
                7,
                Path(tmp, f"{source}-{name}.parquet"),
                int(max_seconds * TICK_RATE),
                1,
            )
            for source in playable_sources()
            for name, path in bundled_scenarios().items()
        ]
        play_group(tasks)
        traces = {t.out.stem: Trace.load(t.out) for t in tasks}
    return {
        name: _digest(t.pf, t.pi, t.cf, t.cb, t.events, t.result, t.meta)
        for name, t in traces.items()
    }
