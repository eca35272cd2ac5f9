"""`mlmove bench cluster`: the same evaluation rounds through the process pool and through a
local Ray instance on the same workers, Ray's per-task cost, and what that projects to on N
nodes.

The pool's wall includes starting its processes; Ray's rounds are timed on a started instance
whose workers have loaded the map (ray_startup_s and map_load_s give those costs, and
ray_over_pool_with_startup adds them back).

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
from simulator.files import atomic_write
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
    run = runner.RunConfig(tuple(configs), iterations, 0, None, 1)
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


def _driver_seconds_per_round(traces: list[Path], root: Path) -> float:
    """What the driver spends on one shipped round: the trace through the object store and
    written to its folder."""
    import ray

    t0 = time.perf_counter()
    for k, path in enumerate(traces):
        data = ray.get(ray.put(path.read_bytes()))
        atomic_write(root / "driver" / f"{k}.parquet", lambda f, data=data: f.write(data))
    return (time.perf_counter() - t0) / len(traces)


def bench_cluster(rounds: int = 24, workers: int = 2) -> dict:
    from sandbox.eval.ray_backend import RayExecutor

    root = Path(tempfile.mkdtemp(prefix="bench-cluster-"))
    pool = max(
        (_rate(_tasks(root / f"pool{k}", rounds), ProcessExecutor(workers)) for k in range(2)),
        key=lambda r: r["rounds_per_s"],
    )  # a pool starts its processes in every map: the better of two
    t0 = time.perf_counter()
    ray = RayExecutor(workers)
    try:
        startup = time.perf_counter() - t0
        loads = list(ray.map_unordered(_map_load_seconds, range(workers * 8)))
        first = _rate(_tasks(root / "first", rounds), ray)  # the instance's first evaluation
        again = _rate(_tasks(root / "again", rounds), ray)
        ray.shared_filesystem = True
        shared = _rate(_tasks(root / "shared", rounds), ray)
        overhead = _overhead_ms(ray)
        driver_s = _driver_seconds_per_round(sorted((root / "again").rglob("*.parquet")), root)
    finally:
        ray.close()
    core_s = (
        pool["wall_s"] * workers / pool["rounds"]
    )  # a round's core seconds, pool's start-up included
    group = runner.GROUP
    per_node = workers * group / (group * core_s + overhead / 1e3)
    return {
        "rounds": rounds,
        "workers": workers,
        "process_pool": pool,
        "ray_shipped": first,
        "ray_shipped_again": again,
        "ray_shared_filesystem": shared,
        "ray_over_pool": first["rounds_per_s"] / pool["rounds_per_s"],
        # as one command sees it: Ray's start and its workers' first map load included, as the
        # pool's wall includes starting its processes
        "ray_over_pool_with_startup": pool["wall_s"] / (first["wall_s"] + startup + max(loads)),
        "ray_startup_s": startup,
        "ray_task_overhead_ms": overhead,
        "map_load_s": {"slowest_task": max(loads), "fastest_task": min(loads)},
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
