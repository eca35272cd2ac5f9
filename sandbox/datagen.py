"""Synthetic demonstrations: self-play of the scripted demonstrator, curated into a dataset.

Agents think every THINK_EVERY ticks here (32 Hz; the simulator repeats their commands in
between, the aim controller scales its steps), a quarter of their cost; the recorded traces and
the 16 Hz samples are unaffected. On 40 seeded 4 v 3 rounds, thinking at 32 or 64 Hz gave the
same kills per round (4.68), CT win rate (0.70 / 0.68), shots per kill (25.4 / 25.8) and round
length (24.1 / 22.5 s).
Round i of a run with seed s has id "s-i"; its start is a random retake (seeded by the id) or
scenario file i mod n of a folder; each team draws its demonstrator style from STYLES. Rounds
already in the dataset are skipped, so an interrupted run resumes where it stopped.
"""

from __future__ import annotations

import functools
import hashlib
import multiprocessing
import time
from pathlib import Path

import numpy as np
from tqdm import tqdm

from model.data.curate import Samples, curate
from model.data.store import DatasetWriter
from sandbox.agents import AgentSystem
from sandbox.agents.demonstrator import DemonstratorConfig
from simulator.map import load_map
from simulator.scenario import RetakesConfig, parse_scenario
from simulator.sim import Simulator

THINK_EVERY = 4  # agents think at 32 Hz during data generation (the sim still runs at 128)
STYLES = {
    "steady": DemonstratorConfig(
        route_temperature=0.5, flank_probability=0.1, wait_probability=0.2, direction_noise=0.05
    ),
    "default": DemonstratorConfig(),
    "loose": DemonstratorConfig(
        route_temperature=2.0,
        flank_probability=0.5,
        start_delay_max=4.0,
        wait_probability=0.5,
        walk_near_enemy=0.7,
        direction_noise=0.2,
    ),
}


def round_seed(round_id: str) -> int:
    """A 32-bit seed from the whole round id (a hash, so ids that share a prefix differ)."""
    return int.from_bytes(hashlib.sha256(round_id.encode()).digest()[:4], "little")


def round_start(starts: str | Path, index: int, rng: np.random.Generator):
    if str(starts) == "retakes":
        return RetakesConfig(offense=int(rng.integers(1, 5)), defense=int(rng.integers(1, 4)))
    files = sorted(Path(starts).glob("*.json"))
    if not files:
        raise FileNotFoundError(f"no scenario files (*.json) in {starts}")
    return parse_scenario(files[index % len(files)])


def play_round(round_id: str, start, styles: tuple[str, str]) -> tuple[Simulator, float]:
    """One demonstrator-vs-demonstrator round; returns the simulator and its wall time."""
    world = load_map()
    seed = round_seed(round_id)
    sim = Simulator(world)
    obs = sim.reset(start, seed=seed)
    options = {
        f"{team}:demonstrator": {"config": STYLES[style]}
        for team, style in zip(("CT", "T"), styles, strict=True)
    }
    agents = AgentSystem(
        world,
        default_source="demonstrator",
        seed=seed,
        policy_options=options,
        think_every=THINK_EVERY,
    )
    agents.reset(obs)
    t0 = time.perf_counter()
    while sim.result is None:
        sim.step(agents.act(sim.observe()) if agents.thinks_at(sim.tick) else None)
    return sim, time.perf_counter() - t0


def _work(task, starts):
    index, round_id = task
    rng = np.random.default_rng(round_seed(round_id))
    styles = tuple(rng.choice(list(STYLES), size=2))
    sim, _ = play_round(round_id, round_start(starts, index, rng), styles)
    samples = curate(sim.trace(), sim.world)
    return (
        round_id,
        samples,
        {
            "styles": list(styles),
            "ticks": sim.tick,
            "result": sim.result.reason,
            "think_every": THINK_EVERY,
        },
    )


def generate(
    out: Path,
    rounds: int,
    starts: str | Path = "retakes",
    workers: int = 1,
    seed: int = 0,
    progress: bool = True,
) -> dict:
    """Play and curate `rounds` rounds into the dataset at `out` (resuming if it exists)."""
    writer = DatasetWriter(out, source=f"demonstrator self-play, starts={starts}, seed={seed}")
    done = writer.done
    tasks = [(i, f"{seed}-{i}") for i in range(rounds) if f"{seed}-{i}" not in done]
    work = functools.partial(_work, starts=starts)
    bar = tqdm(total=len(tasks), disable=not progress, unit="round", desc="self-play")
    try:
        if workers > 1:
            with multiprocessing.get_context("spawn").Pool(workers) as pool:
                for result in pool.imap_unordered(work, tasks, chunksize=4):
                    _store(writer, result, bar)
        else:
            for task in tasks:
                _store(writer, work(task), bar)
    finally:
        writer.close()
        bar.close()
    return writer.manifest["counts"]


def _store(writer: DatasetWriter, result: tuple[str, Samples, dict], bar) -> None:
    round_id, samples, info = result
    writer.add(round_id, samples, info)
    bar.update(1)
