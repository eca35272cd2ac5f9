"""Synthetic demonstrations: self-play of the scripted demonstrator, curated into a dataset.

Agents think every THINK_EVERY ticks here (32 Hz; the simulator repeats their commands in
between, the aim controller scales its steps), a quarter of their cost; the recorded traces and
the 16 Hz samples are unaffected. On 40 seeded 4 v 3 rounds, thinking at 32 or 64 Hz gave the
same kills per round (4.68), CT win rate (0.70 / 0.68), shots per kill (25.4 / 25.8) and round
length (24.1 / 22.5 s).
Round i of a run with seed s has id "s-i"; its start comes from a StartMix: a weighted mixture
of the retakes random mode and folders of scenario files (e.g. real plant states), drawn by the
generator seeded from the id. Each team draws its demonstrator style from STYLES. Rounds
already in the dataset are skipped, so an interrupted run resumes where it stopped.
"""

from __future__ import annotations

import functools
import hashlib
import time
from collections.abc import Mapping
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
from tqdm import tqdm

from model.data.curate import Samples, curate
from model.data.store import DatasetWriter
from sandbox.agents import AgentSystem
from sandbox.agents.demonstrator import DemonstratorConfig
from sandbox.eval.executor import Executor, local_executor
from simulator.map import load_map
from simulator.scenario import (
    RetakesConfig,
    Scenario,
    ScenarioError,
    parse_scenario,
    scenario_files,
)
from simulator.sim import Simulator

BATCH = 4  # rounds per task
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


RETAKES = "retakes"


class StartError(ValueError):
    """A --starts value that names no usable source; says what is allowed."""


@dataclass(frozen=True)
class StartMix:
    """Where rounds start: (source, weight) pairs, a source being "retakes" (random 1-4 CT v
    1-3 T on the spawn areas) or a folder of scenario files. Written "SOURCE[:WEIGHT],..."
    (weights default to 1 and are normalised)."""

    sources: tuple[tuple[str, float], ...]

    @classmethod
    def parse(cls, text: str) -> StartMix:
        sources = []
        for item in str(text).split(","):
            name, weight = item.strip(), 1.0
            head, sep, tail = name.rpartition(":")
            if sep and _is_number(tail):
                name, weight = head, float(tail)
            if not name or not (weight > 0 and np.isfinite(weight)):
                raise StartError(f"--starts item {item!r}: want SOURCE[:WEIGHT], weight > 0")
            if name != RETAKES:
                _check_scenarios(name)
            sources.append((name, weight))
        return cls(tuple(sources))

    def __str__(self) -> str:
        return ",".join(f"{name}:{weight:g}" for name, weight in self.sources)

    def draw(self, rng: np.random.Generator) -> tuple[str, RetakesConfig | Scenario]:
        """(a label of the start, the start) for one round."""
        weights = np.array([w for _, w in self.sources])
        name = self.sources[int(rng.choice(len(weights), p=weights / weights.sum()))][0]
        if name == RETAKES:
            start = RetakesConfig(offense=int(rng.integers(1, 5)), defense=int(rng.integers(1, 4)))
            return RETAKES, start
        files = _scenario_files(name)
        path = files[int(rng.integers(len(files)))]
        return path.name, parse_scenario(path)


def _check_scenarios(folder: str) -> None:
    """A folder of scenario files that all load (a bad one fails the run before it starts)."""
    try:
        files = scenario_files(folder)
    except ScenarioError as exc:
        raise StartError(f"--starts {exc}") from exc
    if not files:
        raise StartError(
            f"--starts source {folder!r} is neither {RETAKES!r} nor a folder of scenario "
            "files (*.json)"
        )


@functools.lru_cache(maxsize=16)
def _scenario_files(folder: str) -> tuple[Path, ...]:
    return tuple(sorted(Path(folder).glob("*.json")))


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def play_round(
    round_id: str, start, styles: tuple[str, str], rules: Mapping | None = None
) -> tuple[Simulator, float]:
    """One demonstrator-vs-demonstrator round; returns the simulator and its wall time."""
    options = style_options("demonstrator", styles, rules)
    sim, agents = new_round(round_id, start, "demonstrator", options)
    return sim, run_round(sim, agents)


def new_round(round_id: str, start, source: str, options: dict) -> tuple[Simulator, AgentSystem]:
    """A reset simulator and its agents (every player on `source`), seeded by the round id."""
    world = load_map()
    seed = round_seed(round_id)
    sim = Simulator(world)
    obs = sim.reset(start, seed=seed)
    agents = AgentSystem(
        world, default_source=source, seed=seed, source_options=options, think_every=THINK_EVERY
    )
    agents.reset(obs)
    return sim, agents


def style_options(source: str, styles: tuple[str, str], rules: Mapping | None = None) -> dict:
    """AgentSystem source options giving each team's `source` its demonstrator style."""
    return {
        f"{team}:{source}": {"config": demonstrator_config(style, rules)}
        for team, style in zip(("CT", "T"), styles, strict=True)
    }


def demonstrator_config(style: str, rules: Mapping | None = None) -> DemonstratorConfig:
    """A style's demonstrator with rules, DemonstratorConfig fields every style shares
    (model.bait's rules: {"bait": True}, {"push_spacing": 0.0})."""
    return replace(STYLES[style], **(rules or {}))


def run_round(sim: Simulator, agents: AgentSystem, max_ticks: float = float("inf")) -> float:
    """Step a reset round to its end or max_ticks (agents think every THINK_EVERY ticks);
    wall seconds."""
    t0 = time.perf_counter()
    while sim.result is None and sim.tick < max_ticks:
        sim.step(agents.act(sim.observe()) if agents.thinks_at(sim.tick) else None)
    return time.perf_counter() - t0


def demonstrations(
    round_id: str, start, styles: tuple[str, str], rules: Mapping | None = None
) -> tuple[Samples, dict]:
    """A demonstrator round's samples (labels from its velocities) and what the manifest
    keeps of it (the rules too)."""
    sim, _ = play_round(round_id, start, styles, rules)
    info = {"ticks": sim.tick, "result": sim.result.reason, "think_every": THINK_EVERY}
    return curate(sim.trace(), sim.world), {**info, **(rules or {})}


def _work(round_id: str, starts: StartMix, play):
    rng = np.random.default_rng(round_seed(round_id))
    styles = tuple(rng.choice(list(STYLES), size=2))
    label, start = starts.draw(rng)
    samples, info = play(round_id, start, styles)
    return round_id, samples, {"styles": list(styles), "start": label, **info}


def _work_batch(round_ids: list[str], starts: StartMix, play) -> list:
    """A few rounds: the executor's unit of work (small against a task's fixed cost)."""
    return [_work(r, starts, play) for r in round_ids]


def generate(
    out: Path,
    rounds: int,
    starts: StartMix | str = RETAKES,
    workers: int = 1,
    seed: int = 0,
    progress: bool = True,
    play=demonstrations,
    source: str = "demonstrator self-play",
    executor: Executor | None = None,
) -> dict:
    """Play and curate `rounds` rounds into the dataset at `out` (resuming if it exists).
    play(round_id, start, styles) -> (samples, info) plays one round (a picklable function:
    demonstrator self-play by default, DAgger rounds in sandbox.data.dagger). The rounds run
    on `executor` (default: a local one of `workers`); their samples come back to this
    process, which alone writes the dataset."""
    starts = starts if isinstance(starts, StartMix) else StartMix.parse(starts)
    executor = executor or local_executor(workers)
    writer = DatasetWriter(out, source=f"{source}, starts={starts}, seed={seed}")
    done = writer.done
    tasks = [f"{seed}-{i}" for i in range(rounds) if f"{seed}-{i}" not in done]
    batches = [tasks[i : i + BATCH] for i in range(0, len(tasks), BATCH)]
    work = functools.partial(_work_batch, starts=starts, play=play)
    bar = tqdm(total=len(tasks), disable=not progress, unit="round", desc=source)
    try:
        for results in executor.map_unordered(work, batches):
            for result in results:
                _store(writer, result, bar)
    finally:
        writer.close()
        bar.close()
    return writer.manifest["counts"]


def _store(writer: DatasetWriter, result: tuple[str, Samples, dict], bar) -> None:
    round_id, samples, info = result
    writer.add(round_id, samples, info)
    bar.update(1)
