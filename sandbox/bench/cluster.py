"""`mlmove bench cluster`: the same evaluation rounds through the process pool and through a
local Ray instance on the same workers, Ray's per-task cost, and what that projects to on N
nodes.

Projection model: a task of G rounds costs G·t + o on one core (t: a round's core seconds,
measured on the pool; o: Ray's per-task overhead, measured with empty tasks), N nodes of c
cores run N·c tasks at once, and the driver takes d seconds per round it receives (shipping
and writing a trace, measured): rounds/s(N) = min(N·c·G / (G·t + o), 1 / d).
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

from sandbox.eval import runner
from sandbox.eval.agents import parse_agents
from sandbox.eval.executor import ProcessExecutor
from simulator.scenario import BUNDLED_DIR

AGENTS = "rulemove,gamebot,demonstrator"
NOOP_TASKS = 400
NODES = (1, 4, 16, 64)


def _noop(task: int) -> int:
    return task


def _map_load_seconds(_task: int) -> float:
    """How long this worker takes to have the map (the first task of a worker loads it)."""
    from simulator.map import load_map

    t0 = time.perf_counter()
    load_map()
    return time.perf_counter() - t0


def _tasks(out: Path, rounds: int) -> list:
    files = runner.scenario_files(BUNDLED_DIR, None)
    configs = parse_agents(AGENTS)
    iterations = -(-rounds // (len(files) * len(configs)))
    run = runner.RunConfig(tuple(configs), iterations, 0, None, None)
    return runner.plan(run, files, out, with_reference=False)[:rounds]


def _rate(tasks, executor) -> dict:
    played = runner.play(tasks, executor, progress=False)
    return {"rounds": played["played"], "wall_s": played["wall_s"],
            "rounds_per_s": played["played"] / played["wall_s"]}  # fmt: skip


def _overhead_ms(executor) -> float:
    """Per-task cost on one worker: the wall of many empty tasks × workers ÷ tasks."""
    list(executor.map_unordered(_noop, range(executor.workers * 4)))  # warm the workers
    t0 = time.perf_counter()
    list(executor.map_unordered(_noop, range(NOOP_TASKS)))
    return (time.perf_counter() - t0) * executor.workers / NOOP_TASKS * 1e3


def bench_cluster(rounds: int = 24, workers: int = 2) -> dict:
    from sandbox.eval.ray_backend import RayExecutor

    root = Path(tempfile.mkdtemp(prefix="bench-cluster-"))
    pool = _rate(_tasks(root / "pool", rounds), ProcessExecutor(workers))
    t0 = time.perf_counter()
    ray = RayExecutor(workers)
    try:
        startup = time.perf_counter() - t0
        ship = _rate(_tasks(root / "ship", rounds), ray)
        ray.shared_filesystem = True
        shared = _rate(_tasks(root / "shared", rounds), ray)
        overhead = _overhead_ms(ray)
        loads = sorted(ray.map_unordered(_map_load_seconds, range(workers * 8)))
    finally:
        ray.close()
    core_s = pool["wall_s"] * workers / pool["rounds"]  # a round's core seconds
    driver_s = max(ship["wall_s"] - shared["wall_s"], 0.0) / ship["rounds"] + 1e-3
    group = runner.GROUP
    per_node = workers * group / (group * core_s + overhead / 1e3)
    return {
        "rounds": rounds,
        "workers": workers,
        "process_pool": pool,
        "ray_shipped_to_driver": ship,
        "ray_shared_filesystem": shared,
        "ray_over_pool": ship["rounds_per_s"] / pool["rounds_per_s"],
        "ray_startup_s": startup,
        "ray_task_overhead_ms": overhead,
        "map_load_s": {"first_task_of_a_worker": loads[-1], "later_tasks": loads[0]},
        "projection": {
            "model": "rounds/s(N) = min(N·c·G / (G·t + o), 1/d)",
            "t_round_core_s": core_s,
            "o_task_s": overhead / 1e3,
            "d_driver_s_per_round": driver_s,
            "G_rounds_per_task": group,
            "c_cores_per_node": workers,
            "rounds_per_s": {str(n): min(n * per_node, 1.0 / driver_s) for n in NODES},
        },
    }
