"""Benchmarks behind `mlmove bench ...`: each returns a dict that the CLI prints as JSON."""

from __future__ import annotations

import time
from collections.abc import Callable

import numba
import numpy as np

from simulator.map import load_map


def _median_us(fn: Callable[[], object], repeats: int) -> float:
    fn()  # compile / warm caches outside the timing
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return float(np.median(times) * 1e6)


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
        "point_to_area_us": _median_us(lambda: m.area_at(feet), repeats),
        "nearest_area_us": _median_us(lambda: m.nearest_area(feet + [0, 0, 500.0]), repeats),
        "los_45_pairs_ms": _median_us(lambda: m.line_of_sight(a, b), repeats) / 1e3,
        "los_45_pairs_visible": int(visible.sum()),
        "map_load_s": load_s,
        "threads": 1,
    }


def _retake_5v5(world, seed: int):
    from simulator.scenario import RetakesConfig, random_retake

    return random_retake(world, RetakesConfig(offense=5, defense=5), np.random.default_rng(seed))


def _fixed_commands(games) -> None:
    """Everyone runs forward-right while turning slowly and holding fire."""
    from simulator.api import Command

    command = Command(forward=1.0, side=0.5, yaw_delta=0.3, fire=True)
    games.set_command(slice(None), slice(None), command)


def bench_sim(seed: int = 0, batch: int = 64) -> dict[str, float]:
    """A 10-player round through the Agent API (recording a trace), then `batch` games stepped
    together by one kernel call per tick; one thread, fixed commands, 40 s rounds."""
    from simulator.constants import ROUND_TIME, TICK_RATE
    from simulator.games import Games
    from simulator.sim import Simulator

    numba.set_num_threads(1)
    world = load_map()
    sim = Simulator(world)
    sim.reset(_retake_5v5(world, seed), seed=seed)
    sim.run(16)  # compile outside the timing
    sim.reset(_retake_5v5(world, seed), seed=seed)
    _fixed_commands(sim.games)
    t0 = time.perf_counter()
    sim.run(int(ROUND_TIME * TICK_RATE))
    single = time.perf_counter() - t0
    game_seconds = sim.tick / TICK_RATE

    games = Games(world, batch, np.random.default_rng(seed))
    for b in range(batch):
        games.load(b, _retake_5v5(world, seed + b))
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
        "player_ticks_per_s_batch64": player_ticks / batch_s,
        "batch": batch,
        "batch_wall_s": batch_s,
        "threads": 1,
    }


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
        obs = sim.reset(_retake_5v5(world, seed + r), seed=seed + r)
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
    play_round("warm-up", _retake_5v5(world, seed), ("default", "default"))
    game_s = wall_s = 0.0
    samples = 0
    for r in range(rounds):
        t0 = time.perf_counter()
        sim, _ = play_round(f"bench-{r}", _retake_5v5(world, seed + r), ("default", "default"))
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


def _percentiles(times_ms: np.ndarray) -> dict[str, float]:
    q = np.percentile(times_ms, [1, 10, 25, 50, 75, 90, 99])
    return {
        "median_ms": float(q[3]),
        "iqr_ms": float(q[4] - q[2]),
        "p1_ms": float(q[0]),
        "p10_ms": float(q[1]),
        "p90_ms": float(q[5]),
        "p99_ms": float(q[6]),
    }


def _matmul_gflops(size: int = 512, repeats: int = 20, trials: int = 9) -> float:
    """Peak single-thread fp32 GEMM rate: the best of several trials, so a scheduler hiccup
    cannot lower the bound (which would flatter the model's ratio to it)."""
    import torch

    a, b = torch.randn(size, size), torch.randn(size, size)
    torch.mm(a, b)
    best = 0.0
    for _ in range(trials):
        t0 = time.perf_counter()
        for _ in range(repeats):
            torch.mm(a, b)
        best = max(best, 2 * size**3 * repeats / (time.perf_counter() - t0) / 1e9)
    return best


def _query_times(fast, players: int, queries: int) -> np.ndarray:
    width = fast.model.config.input_width  # twice the features for HISTORY models
    tokens = np.random.default_rng(0).normal(size=(1, players, width)).astype(np.float32)
    fast.logits(tokens)  # warm-up outside the timing
    times = np.empty(queries)
    for i in range(queries):
        t0 = time.perf_counter()
        fast.logits(tokens)
        times[i] = time.perf_counter() - t0
    return times * 1e3


def bench_inference(queries: int = 1000, checkpoint=None) -> dict:
    """One-thread ONNX Runtime latency of the default architecture (random weights) on a
    10-player and a 4 v 3 query, against the compute bound from the measured matmul rate."""
    import torch

    from model.net import ModelConfig, MovementModel

    torch.set_num_threads(1)
    gflops = _matmul_gflops()
    config = ModelConfig()
    result = _timed_queries(MovementModel(config), gflops, queries)
    ten = result["ten_players"]
    result.update(
        median_ms=ten["median_ms"],
        ratio_to_bound=ten["ratio_to_bound"],
        amortized_ms_per_tick=ten["median_ms"] / 16,
        matmul_gflops=gflops,
        queries=queries,
        threads=1,
        model=config.to_dict(),
    )
    if checkpoint is not None:
        from model.train import load_model

        shipped = load_model(checkpoint)
        result["checkpoint"] = {
            **_timed_queries(shipped, gflops, queries),
            "path": str(checkpoint),
            "model": shipped.config.to_dict(),
        }
    return result


def _timed_queries(model, gflops: float, queries: int) -> dict:
    """Latency of a 10-player and a 4 v 3 query, each against its compute bound."""
    from model.infer import FastPolicyModel, model_flops

    fast = FastPolicyModel(model)
    out = {}
    for key, players in (("ten_players", 10), ("four_v_three", 7)):
        stats = _percentiles(_query_times(fast, players, queries))
        flops = model_flops(model.config, players)
        bound_ms = flops / (gflops * 1e9) * 1e3
        out[key] = {
            **stats,
            "flops": flops,
            "bound_ms": bound_ms,
            "ratio_to_bound": stats["median_ms"] / bound_ms,
        }
    return out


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
    from sandbox.data.generate import new_round
    from sandbox.eval.agents import PLAYABLE
    from simulator.constants import TICK_RATE

    numba.set_num_threads(1)
    world = load_map()
    out: dict[str, dict[str, str]] = {}
    for source in PLAYABLE:
        for r in range(rounds):
            sim, agents = new_round(f"hash-{r}", _retake_5v5(world, r), source, {})
            while sim.result is None and sim.tick < max_seconds * TICK_RATE:
                sim.step(agents.act(sim.observe()) if agents.thinks_at(sim.tick) else None)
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

    from sandbox.eval.agents import PLAYABLE, AgentConfig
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
            for source in PLAYABLE
            for name, path in bundled_scenarios().items()
        ]
        play_group(tasks)
        traces = {t.out.stem: Trace.load(t.out) for t in tasks}
    return {
        name: _digest(t.pf, t.pi, t.cf, t.cb, t.events, t.result, t.meta)
        for name, t in traces.items()
    }
