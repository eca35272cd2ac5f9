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

Why a worker plays one game at a time, even for MLMove: the exported ONNX graph takes one
game's living players, (1, players, F), and every token attends to every other, so putting
several games' players into one call is not exact (players would attend across games). The
torch model's batch axis is exact but pads every game to 10 players and runs eager torch.
Measured on this machine (default architecture, one thread): 1.42 ms for 5 players, 2.52 ms
for 10, 9.11 ms for 40, so a query's cost is already within ~20% of linear in players and
there is little to amortise; and with the bundled checkpoint the model is ~4% of an MLMove
round's time (the behaviour trees, coordinators and simulator are the rest). What is exact
is batched: one query per game per decision for the living players of both teams together.
Each worker process builds the ONNX session once and reuses it for all its rounds.
"""

from __future__ import annotations

import json
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from tqdm import tqdm

from sandbox.agents import AgentSystem
from sandbox.datagen import round_seed
from simulator.constants import TICK_RATE
from simulator.files import atomic_write
from simulator.map import load_map
from simulator.scenario import ScenarioError, parse_scenario
from simulator.sim import Simulator

from .agents import REFERENCE, AgentConfig, EvalError
from .executor import Executor

REFERENCE_AGENT = AgentConfig(REFERENCE, "demonstrator")
THINK_EVERY = (1, 2, 4, 8, 16)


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
    files = sorted(Path(folder).glob("*.json"))
    if not files:
        raise EvalError(f"no scenario files (*.json) in {folder}")
    files = files[:max_scenarios] if max_scenarios else files
    for path in files:
        try:
            parse_scenario(path)
        except ScenarioError as exc:
            raise EvalError(f"scenario {path}: {exc}") from exc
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
    text = json.dumps(record, indent=1).encode()
    atomic_write(path, lambda f: f.write(text))


def play_round(task: RoundTask) -> RoundInfo:
    """Play one round and save its trace (the executor's unit of work)."""
    world = load_map()
    sim = Simulator(world)
    obs = sim.reset(parse_scenario(task.scenario), seed=task.seed)
    agents = AgentSystem(
        world,
        default_source=task.agent.source,
        seed=task.seed,
        policy_options=task.agent.policy_options(),
        think_every=task.think_every,
    )
    agents.reset(obs)
    limit = task.max_ticks if task.max_ticks is not None else float("inf")
    t0 = time.perf_counter()
    while sim.result is None and sim.tick < limit:
        sim.step(agents.act(sim.observe()) if agents.thinks_at(sim.tick) else None)
    wall = time.perf_counter() - t0
    trace = sim.trace()
    trace.meta["eval"] = {
        "configuration": task.agent.spec,
        "iteration": task.iteration,
        "scenario": task.scenario.stem,
        "think_every": task.think_every,
    }
    trace.save(task.out)
    reason = sim.result.reason if sim.result else None
    return RoundInfo(task.agent.label, task.iteration, task.scenario.stem, sim.tick, wall, reason)


def play(tasks: Sequence[RoundTask], executor: Executor, progress: bool = True) -> dict:
    """Play the tasks whose trace is missing; returns counts and timings of this call."""
    pending = [t for t in tasks if not t.out.is_file()]
    infos: list[RoundInfo] = []
    t0 = time.perf_counter()
    with tqdm(
        total=len(pending), disable=not progress, unit="round", desc="rounds", smoothing=0.05
    ) as bar:
        bar.set_postfix(skipped=len(tasks) - len(pending))
        for info in executor.map_unordered(play_round, pending):
            infos.append(info)
            bar.update(1)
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
