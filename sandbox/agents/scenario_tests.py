"""Behaviour tests for agents (dissertation §8.3), written as JSON under scenarios/tests/.

Each test has four phases: initialise (start state, movement sources, frozen players, game
state edits, agent memories and team beliefs), run (constraints checked every tick),
validate (goals that must be met before the time limit, and conditions at its end), and
human handling (players listed under "humans" are driven from outside, so nothing about
them is checked).

A file may hold a "matrix" (every movement source × bombsite × offense spawn area),
expanded into one case per combination. Conditions:
  dead {player} · in_place {player, place} · result {winner, reason?}
  aiming_at {player, point, within_deg} · target {player, kind_is}
  danger_covers {team, places, at_least, within}
  possible_not_visible {team}  — enemies out of view have possible areas, none of them seen
  spacing {ahead, behind, min}  — behind stays at least min farther from the bomb
Any condition takes "negate": true; constraints take "after": seconds.
"""

from __future__ import annotations

import itertools
import json
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from simulator.api import Observation
from simulator.constants import EYE_CROUCHED, EYE_STANDING, TICK_RATE
from simulator.map import Map
from simulator.scenario import BUNDLED_DIR
from simulator.sim import Simulator
from simulator.spawns import SPAWNS

from .system import AgentSystem

TEST_DIR = BUNDLED_DIR / "tests"  # the behaviour tests


class ScenarioTestError(ValueError):
    """A malformed test file; the message names the file and the field."""


@dataclass
class Case:
    name: str
    spec: dict


@dataclass
class Outcome:
    name: str
    passed: int = 0
    runs: int = 0
    failures: list[str] = field(default_factory=list)

    @property
    def rate(self) -> float:
        return self.passed / self.runs if self.runs else 0.0


def available_tests(folder: Path = TEST_DIR) -> dict[str, Path]:
    return {p.stem: p for p in sorted(folder.glob("*.json"))}


def load_cases(path: Path, world: Map) -> tuple[list[Case], float]:
    """The cases of one test file and the pass rate it requires."""
    try:
        spec = json.loads(Path(path).read_text())
    except (OSError, json.JSONDecodeError) as exc:
        raise ScenarioTestError(f"{path}: {exc}") from exc
    for key in ("scenario", "time_limit"):
        if key not in spec and not (key == "scenario" and "matrix" in spec):
            raise ScenarioTestError(f"{path.name}: missing field {key!r}")
    for cond in spec.get("constraints", []) + spec.get("succeed_when", []) + spec.get("final", []):
        if cond.get("kind") not in _CHECKS:
            raise ScenarioTestError(
                f"{path.name}: unknown condition kind {cond.get('kind')!r}; "
                f"allowed: {', '.join(_CHECKS)}"
            )
    rate = float(spec.get("pass_rate", 1.0))
    if "matrix" not in spec:
        return [Case(path.stem, spec)], rate
    return [Case(f"{path.stem}[{label}]", s) for label, s in _expand(spec, world)], rate


def _expand(spec: dict, world: Map):
    """matrix: {"source": [...], "site": [...]} with one case per offense spawn area too."""
    m = spec["matrix"]
    for source, site in itertools.product(m["source"], m["site"]):
        for area_id in SPAWNS[site]["CT"]:
            at = world.centres[world.index_of(area_id)[0]]
            case = {k: v for k, v in spec.items() if k != "matrix"}
            case["scenario"] = {
                "bombsite": site,
                "players": [{"team": "CT", "position": at.round(3).tolist()}],
            }
            case["default_source"] = source
            case["succeed_when"] = [
                {"kind": "in_place", "player": "CT0", "place": f"Bombsite{site}"}
            ]
            yield f"{source},{site},{area_id}", case


def run_case(
    case: Case,
    world: Map,
    seed: int,
    movement: str | None = None,
    source_options: Mapping[str, dict] | None = None,
) -> str | None:
    """None when the case passes, else why it failed. movement: run the test's RuleMove
    players with this movement source instead (e.g. "mlmove"); source_options: AgentSystem's
    (e.g. {"mlmove": {"checkpoint": path}} for a candidate model)."""
    spec = case.spec

    def source(name: str) -> str:
        return movement if movement and name == "rulemove" else name

    sim = Simulator(world)
    obs = sim.reset(spec["scenario"], seed=seed)
    humans = set(spec.get("humans", []))
    sources = {
        **{n: source(s) for n, s in spec.get("sources", {}).items()},
        **{h: "human" for h in humans},
    }
    agents = AgentSystem(
        world,
        sources,
        seed=seed,
        default_source=source(spec.get("default_source", "rulemove")),
        source_options=source_options,
    )
    agents.reset(obs)
    agents.frozen = set(spec.get("frozen", []))
    if spec.get("game_state"):
        sim.set_state(players=spec["game_state"])
    for team, beliefs in spec.get("possible", {}).items():
        for enemy, places in beliefs.items():
            agents.set_possible(team, enemy, places)
    for name, memories in spec.get("memory", {}).items():
        for enemy, m in memories.items():
            agents.set_memory(name, enemy, m["position"], -float(m.get("age", 0.0)))
    ticks = round(float(spec["time_limit"]) * TICK_RATE)
    pending = list(spec.get("succeed_when", []))
    # with goals and nothing to check at the end, stop once the goals are met; otherwise run
    # to the time limit so every constraint is checked throughout
    stop_early = bool(pending) and not spec.get("final")
    for _ in range(ticks):
        obs = sim.observe()
        now = obs.tick / TICK_RATE
        for c in spec.get("constraints", []):
            if now >= c.get("after", 0.0) and not _holds(c, obs, agents, humans):
                return f"constraint {c} broken at {now:.2f} s"
        pending = [c for c in pending if not _holds(c, obs, agents, humans)]
        if stop_early and not pending:
            return None
        if sim.result is not None:
            break
        sim.step(agents.act(obs))
    if pending:
        return f"not met within {spec['time_limit']} s: {pending}"
    obs = sim.observe()
    for c in spec.get("final", []):
        if not _holds(c, obs, agents, humans):
            return f"final condition {c} does not hold"
    return None


def run_tests(
    paths: dict[str, Path],
    world: Map,
    seeds: int,
    movement: str | None = None,
    source_options: Mapping[str, dict] | None = None,
) -> list[tuple[Outcome, float]]:
    results = []
    for path in paths.values():
        cases, rate = load_cases(path, world)
        outcome = Outcome(path.stem)
        for case, seed in itertools.product(cases, range(seeds)):
            why = run_case(case, world, seed, movement, source_options)
            outcome.runs += 1
            if why is None:
                outcome.passed += 1
            else:
                name = case.name.replace("rulemove", movement) if movement else case.name
                outcome.failures.append(f"{name} seed {seed}: {why}")
        results.append((outcome, rate))
    return results


# --- conditions -----------------------------------------------------------------------------
def _holds(cond: dict, obs: Observation, agents: AgentSystem, humans: set[str]) -> bool:
    names = {cond.get(k) for k in ("player", "ahead", "behind")} - {None}
    if names & humans:
        return True  # a human joined: their player is skipped
    value = _CHECKS[cond["kind"]](cond, obs, agents)
    return not value if cond.get("negate") else value


def _dead(c, obs, agents) -> bool:
    return not obs.alive[obs.slot(c["player"])]


def _in_place(c, obs, agents) -> bool:
    s = obs.slot(c["player"])
    return bool(obs.alive[s]) and agents.world.place_of([obs.area[s]])[0] == c["place"]


def _result(c, obs, agents) -> bool:
    r = obs.result
    return r is not None and r.winner == c["winner"] and c.get("reason", r.reason) == r.reason


def _aiming_at(c, obs, agents) -> bool:
    s = obs.slot(c["player"])
    eye = obs.position[s] + [0.0, 0.0, EYE_CROUCHED if obs.crouching[s] else EYE_STANDING]
    d = np.asarray(c["point"], dtype=float) - eye
    yaw = math.degrees(math.atan2(d[1], d[0]))
    pitch = -math.degrees(math.atan2(d[2], math.hypot(d[0], d[1])))
    off_yaw = abs((yaw - obs.yaw[s] + 180.0) % 360.0 - 180.0)
    return math.hypot(off_yaw, pitch - obs.pitch[s]) <= c.get("within_deg", 10.0)


def _target(c, obs, agents) -> bool:
    target = agents.inspect(c["player"]).get("target")
    return target is not None and target[0] == c["kind_is"]


def _danger_covers(c, obs, agents) -> bool:
    """At least `at_least` of the places have an assigned danger area in or within `within`
    units of them."""
    world = agents.world
    danger = [a for a in agents.team_state(c["team"]).danger.values() if a >= 0]
    if not danger:
        return False
    covered = 0
    for place in c["places"]:
        areas = world.areas_of_place(place)
        gap = np.linalg.norm(
            world.centres[danger][:, None, :2] - world.centres[areas][None, :, :2], axis=2
        )
        covered += bool(gap.min() <= c.get("within", 250.0))
    return covered >= c["at_least"]


def _possible_not_visible(c, obs, agents) -> bool:
    coordinator = agents.coordinators[c["team"]]
    for e in coordinator.enemies:
        if obs.alive[e] and e not in coordinator.in_view:  # a seen enemy's set is its area
            areas = coordinator.possible[e]
            if not areas.any() or (areas & coordinator.visible).any():
                return False
    return True


def _spacing(c, obs, agents) -> bool:
    a, b = obs.slot(c["ahead"]), obs.slot(c["behind"])
    if not (obs.alive[a] and obs.alive[b]):
        return True
    world = agents.world
    bomb = int(world.nearest_area(obs.bomb_position + [0.0, 0.0, 1.0])[0])
    gap = world.walking_distance(obs.position[b], bomb) - world.walking_distance(
        obs.position[a], bomb
    )
    return bool(gap >= c["min"])


_CHECKS = {
    "dead": _dead,
    "in_place": _in_place,
    "result": _result,
    "aiming_at": _aiming_at,
    "target": _target,
    "danger_covers": _danger_covers,
    "possible_not_visible": _possible_not_visible,
    "spacing": _spacing,
}
