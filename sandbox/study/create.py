"""Making a study: one unlabeled clip per scenario × configuration, every configuration of a
scenario started from the same state with the same seed, so the movement is all that differs.

Clips get random ids (`secrets`), so neither a file name nor a clip's place in a list says
which configuration played it. Every clip, an agent's round or a recorded human's, is drawn by
`replay_trace` from its round's trace: one drawing path for all, with no agent state to draw,
so nothing but the movement can give a configuration away. The study folder is built under a
temporary name and renamed into place, so it is complete or absent.
"""

from __future__ import annotations

import secrets
import shutil
from pathlib import Path

from tqdm import tqdm

from sandbox.agents import AgentError, playable_sources
from sandbox.service.clips import standalone_html
from sandbox.view.offline import play_round, replay_trace
from simulator.map import Map, load_map
from simulator.scenario import (
    Scenario,
    ScenarioError,
    bundled_scenarios,
    check_on_mesh,
    parse_scenario,
)
from simulator.trace import Trace, TraceError

from .store import Study, StudyError

HUMAN_TRACE = "human-trace"  # a recorded round from --human-traces, replayed
CLIP_TITLE = "Clip"  # the same for every clip page


def configurations() -> list[str]:
    """The configurations a study can compare."""
    return [*sorted(playable_sources()), HUMAN_TRACE]


def parse_agents(text: str) -> list[str]:
    """Comma-separated configuration names, each known and listed once."""
    agents = [a.strip() for a in text.split(",") if a.strip()]
    allowed = configurations()
    unknown = [a for a in agents if a not in allowed]
    if unknown:
        raise StudyError(f"unknown agent(s) {unknown}; allowed: {', '.join(allowed)}")
    if len(agents) < 2 or len(set(agents)) != len(agents):
        raise StudyError(f"--agents needs at least two different configurations, got {agents}")
    return agents


def resolve_scenarios(spec: str) -> dict[str, Scenario]:
    """A folder of scenario files (*.json), or comma-separated names of bundled scenarios."""
    folder = Path(spec)
    if folder.is_dir():
        paths = {p.stem: p for p in sorted(folder.glob("*.json"))}
        if not paths:
            raise StudyError(f"no scenario files (*.json) in {folder}")
    else:
        bundled = bundled_scenarios()
        names = [n.strip() for n in spec.split(",") if n.strip()]
        unknown = [n for n in names if n not in bundled]
        if unknown or not names:
            raise StudyError(
                f"{spec!r} is neither a folder nor a list of bundled scenarios (unknown: "
                f"{unknown}); bundled: {', '.join(bundled)}"
            )
        paths = {n: bundled[n] for n in names}
    scenarios = {}
    for name, path in paths.items():
        try:
            scenarios[name] = parse_scenario(path)
        except ScenarioError as exc:
            raise StudyError(f"scenario {name} ({path}): {exc}") from exc
    return scenarios


def load_human_traces(folder: Path | None, scenarios: dict[str, Scenario]) -> dict[str, Trace]:
    """FOLDER/<scenario>.parquet for every scenario; a missing or mismatched one is an error
    naming the scenario."""
    if folder is None:
        raise StudyError(f"{HUMAN_TRACE} needs --human-traces DIR holding <scenario>.parquet")
    traces = {}
    for name, scenario in scenarios.items():
        path = Path(folder) / f"{name}.parquet"
        if not path.is_file():
            raise StudyError(f"no human trace for scenario {name!r}: expected {path}")
        try:
            trace = Trace.load(path)
        except TraceError as exc:
            raise StudyError(f"human trace for scenario {name!r}: {exc}") from exc
        site = trace.meta.get("scenario", {}).get("bombsite")
        if site != scenario.bombsite:
            raise StudyError(
                f"human trace {path} is a round at site {site}; scenario {name!r} is at "
                f"site {scenario.bombsite}"
            )
        traces[name] = trace
    return traces


def create_study(
    out: Path,
    scenarios: dict[str, Scenario],
    agents: list[str],
    seed: int = 0,
    max_seconds: float = 40.0,
    human_traces: Path | None = None,
    world: Map | None = None,
    progress: bool = True,
) -> Study:
    """Render every clip into a new study folder `out` (absent or empty) and return the study."""
    out = Path(out)
    if out.exists() and (not out.is_dir() or any(out.iterdir())):
        raise StudyError(f"{out} already exists and is not an empty folder; choose another --out")
    world = world or load_map()
    for name, scenario in scenarios.items():
        try:
            check_on_mesh(world, scenario)
        except ScenarioError as exc:
            raise StudyError(f"scenario {name}: {exc}") from exc
    humans = load_human_traces(human_traces, scenarios) if HUMAN_TRACE in agents else {}

    tmp = out.parent / f".{out.name}.partial-{secrets.token_hex(4)}"
    (tmp / "clips").mkdir(parents=True)
    try:
        clips, configs = {}, {}
        jobs = [(name, agent) for name in scenarios for agent in agents]
        for name, agent in tqdm(jobs, desc="study clips", unit="clip", disable=not progress):
            if agent == HUMAN_TRACE:
                trace = humans[name]
            else:
                trace = _play(world, scenarios[name], agent, seed, max_seconds)
            recording = replay_trace(world, trace, max_seconds)
            clip_id = secrets.token_hex(8)
            (tmp / "clips" / f"{clip_id}.viser").write_bytes(recording)
            (tmp / "clips" / f"{clip_id}.html").write_text(standalone_html(recording, CLIP_TITLE))
            clips.setdefault(name, []).append(clip_id)
            configs[clip_id] = agent
        study = Study(
            scenarios={name: tuple(sorted(ids)) for name, ids in clips.items()},
            configs=configs,
            settings={"agents": agents, "seed": seed, "max_seconds": max_seconds},
        )
        study.save(tmp)
        if out.exists():
            out.rmdir()
        tmp.rename(out)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return study


def _play(world: Map, scenario: Scenario, agent: str, seed: int, max_seconds: float) -> Trace:
    """The round's trace with every player on one movement source."""
    try:
        return play_round(world, scenario, agent, seed, max_seconds)
    except AgentError as exc:
        raise StudyError(str(exc)) from exc
