"""Playing the evaluation's rounds: every scenario with every configuration (all players of
a round on that configuration), `iterations` times with different seeds, plus a demonstrator
reference when none is given, through one Executor. Resumable: a round whose trace exists
is not played again.

Layout under the output folder:
    traces/<label>/<iteration>/<scenario>.parquet   the rounds under test
    reference/<scenario>.parquet                    the generated reference (no --reference)
    run.json                                        what the rounds were played with

Seeds are common random numbers: round (iteration i, scenario s) has the same simulator and
agent seed for every configuration, so configurations differ by their agents only.

A worker plays its rounds in groups of GROUP games stepped in lockstep. At each 125 ms
decision the learned model is queried once for the group: the living players of every game
whose agents are deciding, in one call of the masked model with a batch of games (exact: no
token attends across games or to the dead; `FastPolicyModel.query_many`), and each game's
MLMove source takes its share (`LearnedMove.prefill`). Measured before batching: the model
was ~4% of an MLMove round (the behaviour trees, coordinators and simulator are the rest),
so batching trims that share rather than the whole.
"""

from __future__ import annotations

import dataclasses
import json
import tempfile
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from tqdm import tqdm

from sandbox.agents import AgentSystem
from sandbox.agents.learned import LearnedMove
from sandbox.data.generate import round_seed
from simulator.constants import TICK_RATE
from simulator.files import atomic_write, write_json
from simulator.map import load_map
from simulator.scenario import ScenarioError, parse_scenario
from simulator.scenario import scenario_files as checked_scenario_files
from simulator.sim import Simulator

from .agents import REFERENCE, AgentConfig, EvalError
from .executor import Executor

REFERENCE_AGENT = AgentConfig(REFERENCE, "demonstrator")
THINK_EVERY = (1, 2, 4, 8, 16)
GROUP = 8  # rounds a worker steps in lockstep


@dataclass(frozen=True)
class RunConfig:
    """How the rounds are played; everything that changes a round's trace."""

    agents: tuple[AgentConfig, ...]
    iterations: int = 5
    seed: int = 0
    max_seconds: float | None = None  # cut rounds short (quick runs); None: play them out
    think_every: int = 1  # agents think every k ticks (1: every tick, as in the game)

    def __post_init__(self) -> None:
        if self.iterations < 1:
            raise EvalError(f"iterations must be at least 1, got {self.iterations}")
        if self.think_every not in THINK_EVERY:
            raise EvalError(f"think_every must be one of {THINK_EVERY}, got {self.think_every}")
        if self.max_seconds is not None and self.max_seconds <= 0:
            raise EvalError(f"max_seconds must be positive, got {self.max_seconds}")

    def record(self) -> dict:
        """What run.json keeps (and a resumed run must agree with)."""
        return {
            "seed": self.seed,
            "max_seconds": self.max_seconds,
            "think_every": self.think_every,
            "agents": {a.label: a.spec for a in self.agents},
        }


@dataclass(frozen=True)
class RoundTask:
    agent: AgentConfig
    iteration: int | None  # None: a reference round
    scenario: Path
    seed: int
    out: Path
    max_ticks: int | None
    think_every: int


@dataclass(frozen=True)
class RoundInfo:
    label: str
    iteration: int | None
    scenario: str
    ticks: int
    wall_s: float  # playing only (not saving)
    result: str | None


def scenario_files(folder: Path, max_scenarios: int | None = None) -> list[Path]:
    """The folder's scenario files in name order (the first max_scenarios), each validated
    here so a bad file fails before any round is played."""
    try:
        files = checked_scenario_files(folder, max_scenarios)
    except ScenarioError as exc:
        raise EvalError(str(exc)) from exc
    if not files:
        raise EvalError(f"no scenario files (*.json) in {folder}")
    return files


def trace_path(out: Path, label: str, iteration: int | None, scenario: str) -> Path:
    if iteration is None:
        return Path(out) / REFERENCE / f"{scenario}.parquet"
    return Path(out) / "traces" / label / str(iteration) / f"{scenario}.parquet"


def plan(
    run: RunConfig, scenarios: Sequence[Path], out: Path, with_reference: bool
) -> list[RoundTask]:
    """Every round of the run (reference rounds first), finished or not."""
    max_ticks = None if run.max_seconds is None else round(run.max_seconds * TICK_RATE)
    jobs: list[tuple[AgentConfig, int | None]] = [(REFERENCE_AGENT, None)] if with_reference else []
    jobs += [(a, i) for i in range(run.iterations) for a in run.agents]
    return [
        RoundTask(
            agent,
            iteration,
            path,
            round_seed(f"{run.seed}-{REFERENCE if iteration is None else iteration}-{path.stem}"),
            trace_path(out, agent.label, iteration, path.stem),
            max_ticks,
            run.think_every,
        )
        for agent, iteration in jobs
        for path in scenarios
    ]


def check_resume(run: RunConfig, out: Path) -> None:
    """Refuse to mix rounds played differently: run.json must agree on the seed, the round
    cut, the think rate and the spec of every label it already has; new labels are added."""
    path = Path(out) / "run.json"
    record = run.record()
    if path.is_file():
        old = json.loads(path.read_text())
        for key in ("seed", "max_seconds", "think_every"):
            if old[key] != record[key]:
                raise EvalError(
                    f"{out} was played with {key}={old[key]!r}, not {record[key]!r}; "
                    "use another --out or the same setting"
                )
        for label, spec in record["agents"].items():
            if old["agents"].get(label, spec) != spec:
                raise EvalError(
                    f"{out} holds configuration {old['agents'][label]!r} under label "
                    f"{label!r}, not {spec!r}; give this one another label"
                )
        record["agents"] = {**old["agents"], **record["agents"]}
    write_json(path, record)


def play_round(task: RoundTask) -> RoundInfo:
    """Play one round and save its trace."""
    return play_group([task])[0]


def play_group(tasks: Sequence[RoundTask]) -> list[RoundInfo]:
    """Play rounds in lockstep (one batched model query per decision) and save their traces
    (the executor's unit of work)."""
    world = load_map()
    games = [_Game(world, t) for t in tasks]
    t0 = time.perf_counter()
    while any(g.running for g in games):
        playing = [g for g in games if g.running]
        observations = {id(g): g.sim.observe() for g in playing if g.agents.thinks_at(g.sim.tick)}
        _batched_queries([g for g in playing if id(g) in observations], observations)
        for g in playing:
            obs = observations.get(id(g))
            g.sim.step(g.agents.act(obs) if obs is not None else None)
    wall = (time.perf_counter() - t0) / len(games)  # lockstep: the group's time, shared
    return [g.save(wall) for g in games]


class _Game:
    def __init__(self, world, task: RoundTask):
        self.task = task
        self.sim = Simulator(world)
        obs = self.sim.reset(parse_scenario(task.scenario), seed=task.seed)
        self.agents = AgentSystem(
            world,
            default_source=task.agent.source,
            seed=task.seed,
            source_options=task.agent.source_options(),
            think_every=task.think_every,
        )
        self.agents.reset(obs)
        self.limit = task.max_ticks if task.max_ticks is not None else float("inf")

    @property
    def running(self) -> bool:
        return self.sim.result is None and self.sim.tick < self.limit

    def learned(self) -> list[LearnedMove]:
        return [s for s in self.agents.distinct_instances() if isinstance(s, LearnedMove)]

    def save(self, wall: float) -> RoundInfo:
        task, sim = self.task, self.sim
        trace = sim.trace()
        trace.meta["eval"] = {
            "configuration": task.agent.spec,
            "iteration": task.iteration,
            "scenario": task.scenario.stem,
            "think_every": task.think_every,
        }
        trace.save(task.out)
        reason = sim.result.reason if sim.result else None
        return RoundInfo(
            task.agent.label, task.iteration, task.scenario.stem, sim.tick, wall, reason
        )


def _batched_queries(games: list[_Game], observations: dict) -> None:
    """One model call per model for the deciding games' learned sources (see the module doc)."""
    by_model: dict[int, list] = {}
    for g in games:
        obs = observations[id(g)]
        if not g.agents.decides_at(obs.tick):
            continue
        for source in g.learned():
            source.observe(obs)  # idempotent: act() observes the same events again
            by_model.setdefault(id(source.model), []).append((source, obs))
    for pending in by_model.values():
        model = pending[0][0].model
        tokens = np.stack([p.tokens(obs) for p, obs in pending])
        alive = np.stack([obs.alive & obs.present for _, obs in pending])
        for (source, obs), dist in zip(pending, model.query_many(tokens, alive), strict=True):
            source.prefill(obs.tick, dist)


def play_group_shipped(tasks: Sequence[RoundTask]) -> list[tuple[RoundInfo, str, bytes]]:
    """play_group on a worker that cannot write to the driver's folder: the traces go to a
    temporary folder of the worker and come back as bytes, with the path each belongs at."""
    with tempfile.TemporaryDirectory(prefix="mlmove-round-") as tmp:
        local = [
            dataclasses.replace(t, out=Path(tmp) / f"{k}.parquet") for k, t in enumerate(tasks)
        ]
        infos = play_group(local)
        return [
            (i, str(t.out), lt.out.read_bytes())
            for i, t, lt in zip(infos, tasks, local, strict=True)
        ]


def play(tasks: Sequence[RoundTask], executor: Executor, progress: bool = True) -> dict:
    """Play the tasks whose trace is missing; returns counts and timings of this call. Workers
    write the traces where the executor's workers share the output folder, else the driver
    writes what they ship back."""
    pending = [t for t in tasks if not t.out.is_file()]
    infos: list[RoundInfo] = []
    t0 = time.perf_counter()
    shared = executor.shared_filesystem
    with tqdm(
        total=len(pending), disable=not progress, unit="round", desc="rounds", smoothing=0.05
    ) as bar:
        bar.set_postfix(skipped=len(tasks) - len(pending))
        groups = [pending[i : i + GROUP] for i in range(0, len(pending), GROUP)]
        for group in executor.map_unordered(play_group if shared else play_group_shipped, groups):
            if not shared:
                for _, path, data in group:
                    atomic_write(Path(path), lambda f, data=data: f.write(data))
                group = [info for info, _, _ in group]
            infos.extend(group)
            bar.update(len(group))
    wall = time.perf_counter() - t0
    per_label: dict[str, list[RoundInfo]] = {}
    for info in infos:
        per_label.setdefault(info.label, []).append(info)
    return {
        "played": len(infos),
        "skipped": len(tasks) - len(pending),
        "workers": executor.workers,
        "wall_s": wall,
        "configurations": {
            label: {
                "rounds": len(rows),
                "mean_round_wall_s": sum(r.wall_s for r in rows) / len(rows),
                "game_seconds": sum(r.ticks for r in rows) / TICK_RATE,
            }
            for label, rows in per_label.items()
        },
    }
