"""The world model and the simulator: map queries, line of sight, stepping rounds."""

from __future__ import annotations

import time

import numba
import numpy as np

from simulator.map import load_map

from .timing import median_us


def bench_map(seed: int = 0, repeats: int = 2000) -> dict[str, float]:
    """Point -> area for 10 points, and line of sight for the 45 pairs of 10 players, on one
    thread. The players stand in one area and nine random areas it sees, so most rays are
    clear and traced to the end (the slow case)."""
    numba.set_num_threads(1)
    t0 = time.perf_counter()
    m = load_map()
    load_s = time.perf_counter() - t0
    rng = np.random.default_rng(seed)
    source = int(np.argmax(m.pvs.sum(axis=1)))
    seen = rng.choice(m.visible_areas(source), size=9, replace=False)
    players = m.eyes[np.r_[source, seen]]
    feet = players - [0.0, 0.0, 64.0]
    i, j = np.triu_indices(10, 1)
    a, b = players[i], players[j]
    visible = m.line_of_sight(a, b)
    return {
        "point_to_area_us": median_us(lambda: m.area_at(feet), repeats),
        "nearest_area_us": median_us(lambda: m.nearest_area(feet + [0, 0, 500.0]), repeats),
        "los_45_pairs_ms": median_us(lambda: m.line_of_sight(a, b), repeats) / 1e3,
        "los_45_pairs_visible": int(visible.sum()),
        "map_load_s": load_s,
        "threads": 1,
    }


def retake_5v5(world, seed: int):
    from simulator.scenario import RetakesConfig, random_retake

    return random_retake(world, RetakesConfig(offense=5, defense=5), np.random.default_rng(seed))


def _fixed_commands(games) -> None:
    """Everyone runs forward-right while turning slowly and holding fire."""
    from simulator.api import Command

    command = Command(forward=1.0, side=0.5, yaw_delta=0.3, fire=True)
    games.set_command(slice(None), slice(None), command)


def bench_sim(seed: int = 0, batch: int = 64) -> dict[str, float]:
    """A 10-player round through the Agent API (recording a trace), what one observe() costs
    (every agent tick pays it), then `batch` games stepped together by one kernel call per
    tick; one thread, fixed commands, 40 s rounds."""
    from simulator.constants import ROUND_TIME, TICK_RATE
    from simulator.games import Games
    from simulator.sim import Simulator

    numba.set_num_threads(1)
    world = load_map()
    sim = Simulator(world)
    sim.reset(retake_5v5(world, seed), seed=seed)
    sim.run(16)  # compile outside the timing
    sim.reset(retake_5v5(world, seed), seed=seed)
    _fixed_commands(sim.games)
    t0 = time.perf_counter()
    sim.run(int(ROUND_TIME * TICK_RATE))
    single = time.perf_counter() - t0
    game_seconds = sim.tick / TICK_RATE
    observe_us = median_us(sim.observe, 2000)

    games = Games(world, batch, np.random.default_rng(seed))
    for b in range(batch):
        games.load(b, retake_5v5(world, seed + b))
    _fixed_commands(games)
    player_ticks, t0 = 0, time.perf_counter()
    for _ in range(int(ROUND_TIME * TICK_RATE)):
        running = games.running
        if not running.any():
            break
        player_ticks += int(games.alive[running].sum())
        games.step()
    batch_s = time.perf_counter() - t0
    return {
        "realtime_factor": game_seconds / single,
        "round_seconds": game_seconds,
        "round_wall_s": single,
        "round_result": sim.result.reason if sim.result else "",
        "observe_us": observe_us,
        "player_ticks_per_s_batch64": player_ticks / batch_s,
        "batch": batch,
        "batch_wall_s": batch_s,
        "threads": 1,
    }
