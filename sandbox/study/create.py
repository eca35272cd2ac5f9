"""Making a study: one unlabeled clip per scenario × configuration, every configuration of a
scenario started from the same state with the same seed, so the movement is all that differs.

Blinding by construction: every clip of a scenario shows the same window of its round (the
first N seconds, or as long as the shortest round lasts), and no round's end is shown unless
every round is still going at the window's end; all clips of a scenario start from the same
camera; clips are rendered in a random order under random ids and every clip file of the
study is padded to one size. Every clip, an agent's round or a recorded human's, is drawn by
`replay_trace` from its round's trace, so nothing but the movement can give a configuration
away. An attention check adds an obviously broken clip (everyone frozen at the start) that an
attentive participant ranks last.

The study folder is built under a temporary name and renamed into place, so it is complete or
absent.
"""

from __future__ import annotations

import datetime
import json
import random
import secrets
import shutil
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.optimize import linear_sum_assignment
from tqdm import tqdm

from sandbox.agents import AgentError, playable_sources
from sandbox.service.clips import standalone_html
from sandbox.view.offline import clip_camera, play_round, replay_trace
from simulator.map import Map, load_map
from simulator.scenario import (
    Scenario,
    ScenarioError,
    bundled_scenarios,
    check_on_mesh,
    parse_scenario,
)
from simulator.trace import Trace, TraceError

from . import record
from .store import ATTENTION, Study, StudyError

HUMAN_TRACE = "human-trace"  # a recorded round from --human-traces, replayed
CLIP_TITLE = "Clip"  # the same for every clip page
END_MARGIN = 1.0  # s cut before a round's end, so the end itself is never shown
START_TOLERANCE = 16.0  # units: a human trace's player this near its scenario's player matches
SHORTEST = "shortest"
DEFAULT_TEXTS = {
    "consent": (
        "This study is about how players move in Counter-Strike. You will watch short clips of "
        "rounds seen from above and rank them by how human-like the movement looks. It takes "
        "about 10 to 20 minutes. Taking part is voluntary and you may stop at any time by "
        "closing this page. We store your rankings, the order the clips were shown in, how long "
        "you watched each clip and your answer to the experience question, under a number, "
        "with nothing that identifies you."
    ),
    "instructions": (
        "Each page shows the same start of a round several times, played by different players. "
        "Watch every clip to its end (each plays by itself; scroll to zoom, drag with the "
        "right mouse button to move the map). Then rank the clips by how human-like the "
        "movement is: 1 = most human-like. Every clip needs a different rank."
    ),
    "experience_question": "How many hours have you played Counter-Strike?",
    "experience_choices": ["none", "under 100", "100 to 1,000", "over 1,000"],
}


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


def parse_window(text: str) -> float | None:
    """`shortest` (None) or a clip length in seconds."""
    if text == SHORTEST:
        return None
    try:
        seconds = float(text)
    except ValueError:
        seconds = float("nan")
    if not 1.0 <= seconds <= 600.0:
        raise StudyError(f"--window must be '{SHORTEST}' or seconds from 1 to 600; got {text!r}")
    return seconds


def load_texts(path: Path | None, experience: bool = True) -> dict:
    """The page's texts: the defaults, overridden by a JSON file's keys."""
    texts = dict(DEFAULT_TEXTS)
    if path is not None:
        try:
            given = json.loads(Path(path).read_text())
        except (OSError, ValueError) as exc:
            raise StudyError(f"--texts {path}: not a readable JSON file ({exc})") from exc
        unknown = (
            set(given) - set(DEFAULT_TEXTS) if isinstance(given, dict) else {"(not an object)"}
        )
        if unknown:
            raise StudyError(
                f"--texts {path}: unknown keys {sorted(unknown)}; allowed: {list(DEFAULT_TEXTS)}"
            )
        texts |= given
    if not experience:
        texts |= {"experience_question": None, "experience_choices": []}
    return texts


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


# --- the human arm ----------------------------------------------------------------------------
def same_start(trace: Trace, scenario: Scenario) -> bool:
    """Whether a trace starts from the scenario's setup: the same bombsite, and per team the
    same number of living players, each within START_TOLERANCE of one of the scenario's."""
    if trace.start.bombsite != scenario.bombsite:
        return False
    for index, team in enumerate(("CT", "T")):
        have = trace.positions[0][trace.alive[0] & (trace.teams == index)]
        want = np.array([p.position for p in scenario.players if p.team == team]).reshape(-1, 3)
        if len(have) != len(want):
            return False
        if len(want):
            cost = np.linalg.norm(have[:, None, :] - want[None, :, :], axis=2)
            rows, cols = linear_sum_assignment(cost)
            if cost[rows, cols].max() > START_TOLERANCE:
                return False
    return True


def provenance(path: Path, folder: Path, trace: Trace) -> dict:
    """Where a human trace came from, as honestly as the files say: who played which slot (a
    sandbox clip's meta.json), or the trace's own origin (an imported demo)."""
    out = {"file": path.relative_to(folder).as_posix(), "sha256": record.sha256(path)}
    meta = path.parent / "meta.json"
    if meta.is_file():
        sources = json.loads(meta.read_text()).get("sources", {})
        out |= {
            "origin": "sandbox clip",
            "sources_at_end": sources,
            "human_slots": sorted(s for s, src in sources.items() if src == "human"),
        }
    else:
        out |= {
            "origin": trace.meta.get("source", "trace file"),
            "human_slots": "all (recorded game)",
        }
    return out


def load_human_traces(
    folder: Path | None, scenarios: dict[str, Scenario]
) -> dict[str, tuple[Trace, dict]]:
    """Per scenario, the first trace under FOLDER (any depth, *.parquet, sorted by path) that
    starts from its setup, with its provenance; a scenario without one is an error."""
    if folder is None:
        raise StudyError(
            f"{HUMAN_TRACE} needs --human-traces DIR holding recorded rounds (*.parquet)"
        )
    folder = Path(folder)
    traces = []
    for path in sorted(folder.rglob("*.parquet")):
        try:
            traces.append((path, Trace.load(path)))
        except TraceError as exc:
            raise StudyError(f"human trace {path}: {exc}") from exc
    found = {}
    for name, scenario in scenarios.items():
        match = next(((p, t) for p, t in traces if same_start(t, scenario)), None)
        if match is None:
            raise StudyError(
                f"no human trace starts from scenario {name!r}: looked at {len(traces)} traces "
                f"under {folder}; one must start at site {scenario.bombsite} with the scenario's "
                f"players (within {START_TOLERANCE:.0f} units). Record it in the sandbox from "
                "that setup (README: the human arm)"
            )
        found[name] = (match[1], provenance(match[0], folder, match[1]))
    return found


# --- windows ----------------------------------------------------------------------------------
def showable(trace: Trace) -> float:
    """How much of a round a clip may show: all of it if it was cut while still going, else up
    to END_MARGIN before its end."""
    length = (trace.n_ticks - 1) / trace.tick_rate
    return length - END_MARGIN if trace.result is not None else length


def scenario_window(name: str, traces: dict[str, Trace], seconds: float | None) -> float:
    """The one length every clip of the scenario shows."""
    room = {agent: showable(t) for agent, t in traces.items()}
    if seconds is None:
        window = min(room.values())
        if window < 1.0:
            raise StudyError(
                f"scenario {name!r}: a round ends within {END_MARGIN + window:.1f} s ({room})"
            )
        return window
    short = {a: round(r, 1) for a, r in room.items() if r < seconds}
    if short:
        raise StudyError(
            f"scenario {name!r}: the rounds of {short} end before the {seconds:g} s window (their "
            f"showable seconds); choose --window {SHORTEST} or a shorter window"
        )
    return seconds


@dataclass
class Plan:
    """What create renders: per scenario the traces by configuration and the window."""

    traces: dict[str, dict[str, Trace]]
    windows: dict[str, float]
    attention: list[str]


def create_study(
    out: Path,
    scenarios: dict[str, Scenario],
    agents: list[str],
    seed: int = 0,
    max_seconds: float = 40.0,
    window: float | None = None,
    attention_checks: int = 0,
    texts: dict | None = None,
    human_traces: Path | None = None,
    command: str = "",
    world: Map | None = None,
    progress: bool = True,
) -> Study:
    """Render every clip into a new study folder `out` (absent or empty) and return the study."""
    out = Path(out)
    if out.exists() and (not out.is_dir() or any(out.iterdir())):
        raise StudyError(f"{out} already exists and is not an empty folder; choose another --out")
    if not 0 <= attention_checks <= len(scenarios):
        raise StudyError(
            f"--attention-checks must be 0 to {len(scenarios)} (one per scenario at most)"
        )
    world = world or load_map()
    for name, scenario in scenarios.items():
        try:
            check_on_mesh(world, scenario)
        except ScenarioError as exc:
            raise StudyError(f"scenario {name}: {exc}") from exc
    humans = load_human_traces(human_traces, scenarios) if HUMAN_TRACE in agents else {}
    plan = _plan(
        world, scenarios, agents, seed, max_seconds, window, attention_checks, humans, progress
    )

    tmp = out.parent / f".{out.name}.partial-{secrets.token_hex(4)}"
    (tmp / "clips").mkdir(parents=True)
    try:
        clips, configs = _render(world, plan, tmp / "clips", progress)
        study = Study(
            scenarios={name: tuple(sorted(ids)) for name, ids in clips.items()},
            configs=configs,
            settings={
                "agents": agents,
                "seed": seed,
                "max_seconds": max_seconds,
                "window": SHORTEST if window is None else window,
                "attention_checks": attention_checks,
                "command": command,
                "created": datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds"),
                "code": record.code_version(),
                "environment": record.environment(),
                "checkpoints": record.checkpoints(agents),
            },
            windows=plan.windows,
            attention={n: c for n, ids in clips.items() for c in ids if configs[c] == ATTENTION},
            texts=texts or load_texts(None),
        )
        extra = {
            name: {
                "scenario": scenarios[name].model_dump(mode="json"),
                **({"human_trace": humans[name][1]} if name in humans else {}),
            }
            for name in scenarios
        }
        study.save(tmp, extra)
        if out.exists():
            out.rmdir()
        tmp.rename(out)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return study


def _plan(
    world, scenarios, agents, seed, max_seconds, window, attention_checks, humans, progress
) -> Plan:
    """Play every round (rendering waits until all windows are known: a round too short for a
    fixed window fails here, before any drawing)."""
    traces: dict[str, dict[str, Trace]] = {}
    jobs = [(name, agent) for name in scenarios for agent in agents]
    for name, agent in tqdm(jobs, desc="study rounds", unit="round", disable=not progress):
        if agent == HUMAN_TRACE:
            trace = humans[name][0]
        else:
            trace = _play(world, scenarios[name], agent, seed, max_seconds)
        traces.setdefault(name, {})[agent] = trace
    windows = {name: scenario_window(name, t, window) for name, t in traces.items()}
    attention = random.SystemRandom().sample(sorted(scenarios), attention_checks)
    return Plan(traces, windows, attention)


def _render(world: Map, plan: Plan, folder: Path, progress: bool) -> tuple[dict, dict]:
    """Every clip in a random order under a random id, then every page padded to one size."""
    jobs = [(n, a, t) for n, by_agent in plan.traces.items() for a, t in by_agent.items()]
    jobs += [(n, ATTENTION, _frozen(next(iter(plan.traces[n].values())))) for n in plan.attention]
    random.SystemRandom().shuffle(jobs)
    cameras = {n: clip_camera(list(t.values()), plan.windows[n]) for n, t in plan.traces.items()}
    clips, configs, pages = {}, {}, {}
    for name, agent, trace in tqdm(jobs, desc="study clips", unit="clip", disable=not progress):
        recording = replay_trace(world, trace, plan.windows[name], cameras[name])
        clip_id = secrets.token_hex(8)
        pages[clip_id] = standalone_html(recording, CLIP_TITLE).encode()
        clips.setdefault(name, []).append(clip_id)
        configs[clip_id] = agent
    size = max(len(p) for p in pages.values())
    for clip_id, page in pages.items():  # the padding is an HTML comment of spaces
        filler = size - len(page)
        padded = page + (b"<!--" + b" " * (filler - 7) + b"-->" if filler >= 7 else b" " * filler)
        (folder / f"{clip_id}.html").write_bytes(padded)
    return clips, configs


def _frozen(trace: Trace) -> Trace:
    """The round held at its first tick for its whole length: the attention check's clip."""
    return trace.at_ticks(np.zeros(trace.n_ticks), trace.tick_rate)


def _play(world: Map, scenario: Scenario, agent: str, seed: int, max_seconds: float) -> Trace:
    """The round's trace with every player on one movement source."""
    try:
        return play_round(world, scenario, agent, seed, max_seconds)
    except AgentError as exc:
        raise StudyError(str(exc)) from exc
