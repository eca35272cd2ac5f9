"""Single-thread latency of the learned model against its compute bound."""

from __future__ import annotations

import time

import numpy as np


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

    from model.config import ModelConfig
    from model.net import MovementModel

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
        if shipped.config.route:
            result["checkpoint"]["route_inputs"] = _percentiles(_route_times(queries))
    return result


def _route_times(queries: int) -> np.ndarray:
    """Milliseconds to find the way to the bomb (model.route) for 10 players standing on
    random area centres: what a route model's live features add to each query."""
    from model import features as F
    from model.route import route_inputs
    from simulator.map import load_map

    world = load_map()
    rng = np.random.default_rng(0)
    raw = np.zeros((queries, 10, F.N_RAW), dtype=np.float32)
    raw[..., :3] = world.centres[rng.integers(0, world.n_areas, (queries, 10))]
    raw[..., F.RAW_NAMES.index("alive")] = 1.0
    raw[..., -3:] = world.plant_position("A")
    route_inputs(world, raw[:1])  # warm-up outside the timing
    times = np.empty(queries)
    for i in range(queries):
        t0 = time.perf_counter()
        route_inputs(world, raw[i : i + 1])
        times[i] = time.perf_counter() - t0
    return times * 1e3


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
