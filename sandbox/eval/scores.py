"""From played rounds to numbers: the metric registry over every configuration × iteration
against the reference, minJADE / minJFDE rolled out from the reference, median ± IQR over
iterations; written as metrics.json plus distributions.npz (what the report's figures draw).

Metrics read traces resampled to METRIC_RATE (16 Hz, the rate datasets sample): a 40 s round
at 128 Hz is ~14 MB in memory, so 1430 of them would not fit, while at 16 Hz a whole
configuration × iteration does. Work goes out through the Executor as one task per
configuration × iteration (and per rollout policy); each worker loads the reference once.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from tqdm import tqdm

from simulator.files import atomic_write
from simulator.map import load_map
from simulator.trace import Trace, TraceError, check_trace

from . import combat, occupancy, trajectory
from .agents import LEARNED, REFERENCE, AgentConfig, EvalError
from .executor import Executor
from .registry import (
    METRICS,
    MetricOptions,
    MetricResult,
    Summary,
    evaluate,
    median_iqr,
    over_runs,
)
from .trajectory import WINDOW_STEPS

METRIC_RATE = 16  # Hz
PER_ROUND = ("ct_win", "round_length", "kills_per_round")  # summarised by their mean per run
# of the traces alone: also given for the reference
DESCRIPTIVE = (
    "mistake_rounds",
    "still_share",
    "stop_seconds",
    "stalled_seconds",
    "stature_switches",
    "site_time_share",
    "cleared_seconds",
    *PER_ROUND,
)
TRAJECTORY = ("min_jade", "min_jfde")  # rolled out from the reference (trajectory tasks)
BASELINE_ORDER = ("ground_truth", "stand_still", "starting_command", "nearest_neighbour")


# --- traces ---------------------------------------------------------------------------------
def resample(trace: Trace, rate: int = METRIC_RATE) -> Trace:
    """Every (native rate / rate)-th tick; event and end ticks map to the sample at or before
    them. Traces at or below `rate` stay."""
    native = trace.tick_rate
    if native <= rate:
        return trace
    if native % rate:
        raise EvalError(f"a {native} Hz trace cannot be resampled to {rate} Hz")
    f = native // rate
    result = None if trace.result is None else {**trace.result}
    if result is not None:
        result["end_tick"] = int(result["end_tick"]) // f
    return Trace(
        meta={**trace.meta, "tick_rate": rate},
        pf=trace.pf[::f].astype(np.float32),
        pi=trace.pi[::f].astype(np.int32),
        cf=trace.cf[::f],
        cb=trace.cb[::f],
        events=[{**e, "tick": int(e["tick"]) // f} for e in trace.events],
        result=result,
    )


def load_traces(paths: Sequence[Path], rate: int = METRIC_RATE) -> list[Trace]:
    out = []
    for path in paths:
        try:
            out.append(resample(Trace.load(path), rate))
        except TraceError as exc:
            raise EvalError(str(exc)) from exc  # it names the file
    return out


def reference_paths(folder: Path) -> list[Path]:
    """Every *.parquet under the folder (imported games or generated rounds), in order, each
    checked to be a whole trace."""
    paths = sorted(Path(folder).rglob("*.parquet"))
    if not paths:
        raise EvalError(f"no traces (*.parquet) under reference folder {folder}")
    for path in paths:
        try:
            check_trace(path)
        except TraceError as exc:
            raise EvalError(f"reference: {exc}") from exc
    return paths


@functools.lru_cache(maxsize=1)
def _reference(paths: tuple[Path, ...], rate: int) -> list[Trace]:
    """The reference, loaded once per worker process."""
    return load_traces(paths, rate)


# --- tasks ----------------------------------------------------------------------------------
@dataclass(frozen=True)
class RunTask:
    """The metrics of one configuration × iteration (label REFERENCE: the reference's own
    descriptive metrics)."""

    label: str
    iteration: int | None
    paths: tuple[Path, ...]
    reference: tuple[Path, ...]
    rate: int
    seed: int


@dataclass(frozen=True)
class RunScores:
    label: str
    iteration: int | None
    metrics: dict[str, MetricResult]
    occupancy: np.ndarray  # (2, cells) CT, T
    kills: np.ndarray  # (2, cells)
    lifetimes: np.ndarray
    shots_per_kill: np.ndarray


def score_run(task: RunTask) -> RunScores:
    world = load_map()
    reference = _reference(task.reference, task.rate)
    traces = reference if task.label == REFERENCE else load_traces(task.paths, task.rate)
    names = DESCRIPTIVE if task.label == REFERENCE else [n for n in METRICS if n not in TRAJECTORY]
    metrics = evaluate(traces, reference, MetricOptions(world, seed=task.seed), names)
    return RunScores(
        task.label,
        task.iteration,
        metrics,
        occupancy.occupancy(traces, world),
        occupancy.kill_locations(traces, world),
        np.concatenate([np.zeros(0), *(combat.lifetimes(t) for t in traces)]),
        np.concatenate([np.zeros(0), *(combat.shots_per_kill(t) for t in traces)]),
    )


@dataclass(frozen=True)
class RolloutTask:
    """minJADE / minJFDE of one policy (a baseline name, or a learned configuration) over the
    first `rounds` reference traces. The nearest-neighbour baseline is cross-fitted: each half
    of those rounds searches the reference without that half, so no window finds itself."""

    policy: str | AgentConfig
    reference: tuple[Path, ...]
    rounds: int
    rate: int
    seed: int


def score_rollouts(task: RolloutTask) -> tuple[str, np.ndarray]:
    """(policy name, (windows, 2) minJADE and minJFDE)."""
    reference = _reference(task.reference, task.rate)
    chosen = range(min(task.rounds, len(reference)))
    if isinstance(task.policy, AgentConfig):
        from .learned_rollout import LearnedRollout

        name, policy = (
            task.policy.label,
            LearnedRollout(load_map(), learned_checkpoint(task.policy)),
        )
    else:
        name, policy = task.policy, trajectory.BASELINES[task.policy](reference, WINDOW_STEPS)
    out = [np.zeros((0, 2))]
    for fold in (chosen[0::2], chosen[1::2]):
        traces = [reference[i] for i in fold]
        if name == "nearest_neighbour":
            rest = [t for i, t in enumerate(reference) if i not in fold and _has_window(t)]
            sites = {t.start.bombsite for t in rest}
            traces = [t for t in traces if t.start.bombsite in sites]
            policy = trajectory.NearestNeighbour(rest) if traces else None
        if traces:
            out.append(trajectory.trajectory_errors(traces, policy, seed=task.seed))
    return name, np.concatenate(out)


def _has_window(trace: Trace) -> bool:
    """Whether a trace is long enough for one rollout window."""
    steps = WINDOW_STEPS * trace.tick_rate * trajectory.STEP_SECONDS
    return trace.n_ticks > steps


def learned_checkpoint(agent: AgentConfig) -> Path:
    from sandbox.agents.learned import DEFAULT_CHECKPOINT

    return agent.checkpoint or DEFAULT_CHECKPOINT


def _score(task: RunTask | RolloutTask):
    return score_run(task) if isinstance(task, RunTask) else score_rollouts(task)


# --- the whole evaluation -------------------------------------------------------------------
def score(
    out: Path,
    agents: Sequence[AgentConfig],
    runs: Mapping[str, Sequence[Sequence[Path]]],
    reference: Sequence[Path],
    executor: Executor,
    rollout_rounds: int = 100,
    seed: int = 0,
    rate: int = METRIC_RATE,
    progress: bool = True,
) -> dict:
    """Score the played rounds (runs: label -> iteration -> trace paths) against the
    reference; writes out/distributions.npz and returns the summary (metrics.json's body)."""
    ref = tuple(reference)
    tasks: list[RunTask | RolloutTask] = [RunTask(REFERENCE, None, ref, ref, rate, seed)]
    for agent in agents:
        for i, paths in enumerate(runs[agent.label]):
            missing = [p for p in paths if not Path(p).is_file()]
            if missing:
                raise EvalError(f"{len(missing)} rounds not played yet, e.g. {missing[0]}")
            tasks.append(RunTask(agent.label, i, tuple(paths), ref, rate, seed))
    if rollout_rounds > 0:
        policies = [*BASELINE_ORDER, *(a for a in agents if a.source == LEARNED)]
        tasks += [RolloutTask(p, ref, rollout_rounds, rate, seed) for p in policies]
    scored: list[RunScores] = []
    rollouts: dict[str, np.ndarray] = {}
    with tqdm(total=len(tasks), disable=not progress, unit="task", desc="metrics") as bar:
        for result in executor.map_unordered(_score, tasks):
            if isinstance(result, RunScores):
                scored.append(result)
            else:
                rollouts[result[0]] = result[1]
            bar.update(1)
    _write_distributions(Path(out) / "distributions.npz", scored)
    return {
        **summarise(agents, scored, rollouts),
        "metric_rate_hz": rate,
        "rollout_rounds": min(rollout_rounds, len(ref)),
        "reference_rounds": len(ref),
    }


def summarise(
    agents: Sequence[AgentConfig], runs: Sequence[RunScores], rollouts: dict[str, np.ndarray]
) -> dict:
    by_label: dict[str, list[RunScores]] = {}
    for run in sorted(runs, key=lambda r: (r.label, r.iteration or 0)):
        by_label.setdefault(run.label, []).append(run)
    configurations = {}
    for agent in agents:
        scored = by_label.get(agent.label, [])
        configurations[agent.label] = {
            "source": agent.source,
            **_model_info(agent),
            "runs": {
                str(r.iteration): {n: _result_json(m) for n, m in r.metrics.items()} for r in scored
            },
            **_summaries([r.metrics for r in scored]),
        }
    reference = by_label.get(REFERENCE, [])
    return {
        "configurations": configurations,
        "reference": _summaries([r.metrics for r in reference]),
        "trajectory": {
            name: {
                "windows": int(len(errors)),
                "min_jade": _summary_json(median_iqr(errors[:, 0][np.isfinite(errors[:, 0])])),
                "min_jfde": _summary_json(median_iqr(errors[:, 1][np.isfinite(errors[:, 1])])),
            }
            for name, errors in rollouts.items()
        },
    }


FIDELITY_METRICS = (
    "occupancy_emd",
    "kill_location_emd",
    "lifetime_wasserstein",
    "shots_per_kill_wasserstein",
    "speed_wasserstein",
)
# divided entry by entry
FIDELITY_ENTRIES = ("side_occupancy_emd", "site_occupancy_emd", "phase_occupancy_emd")


def noise_floor_ratios(summary: dict, floor: str) -> dict:
    """Each configuration's distance to the reference ÷ the noise floor's (the demonstrator
    with other seeds against the demonstrator reference): 1 = as close as the teacher gets
    to itself. None where either median is undefined or the floor's is 0."""
    base = summary["configurations"][floor]
    ratios = {}
    for label, config in summary["configurations"].items():
        row = {
            name: _ratio(config["summary"][name], base["summary"][name])
            for name in FIDELITY_METRICS
        }
        for name in FIDELITY_ENTRIES:
            if name not in config["entries"] or name not in base["entries"]:
                continue  # scored before that split existed
            pairs = zip(config["entries"][name], base["entries"][name], strict=True)
            row[name] = [_ratio(mine, theirs) for mine, theirs in pairs]
        ratios[label] = row
    return {"label": floor, "ratios": ratios}


def _ratio(mine: dict, theirs: dict) -> float | None:
    a, b = mine["median"], theirs["median"]
    return a / b if a is not None and b else None


def _model_info(agent: AgentConfig) -> dict:
    """Checkpoint and architecture of a learned configuration (the report matches ablations
    to the dissertation's by their no_attention / history flags)."""
    if agent.source != LEARNED:
        return {"checkpoint": None, "model": None}
    from model.train import load_model

    path = learned_checkpoint(agent)
    return {"checkpoint": str(path), "model": load_model(path).config.to_dict()}


def _summaries(runs: Sequence[dict[str, MetricResult]]) -> dict:
    """Median ± IQR over runs of each metric ("summary"), and per entry of the vector ones
    (teamwork configurations, mistake sites: "entries")."""
    summary, entries = {}, {}
    for name in runs[0] if runs else ():
        results = [r[name] for r in runs]
        if name in PER_ROUND:
            results = [
                MetricResult.of(np.mean(m.value[m.valid]) if m.valid.any() else np.nan)
                for m in results
            ]
        summary[name] = _summary_json(over_runs(results))
        if results[0].value.ndim == 1 and name not in PER_ROUND:
            stacked = [np.where(m.valid, m.value, np.nan) for m in results]
            entries[name] = [
                _summary_json(median_iqr(col[np.isfinite(col)])) for col in np.stack(stacked).T
            ]
    return {"summary": summary, "entries": entries}


def _finite(x: float) -> float | None:
    return float(x) if math.isfinite(x) else None


def _summary_json(s: Summary) -> dict:
    return {"median": _finite(s.median), "iqr": _finite(s.iqr), "n": s.n}


def _result_json(m: MetricResult) -> dict:
    return {
        "value": [_finite(v) for v in np.ravel(m.value)],
        "valid": np.ravel(m.valid).tolist(),
        "shape": list(m.value.shape),
    }


def _write_distributions(path: Path, runs: Sequence[RunScores]) -> None:
    """Per label, pooled over its iterations: occupancy and kill grids, lifetimes, shots per
    kill (keys "<label>/<what>")."""
    pooled: dict[str, np.ndarray] = {}
    for run in runs:
        for field in ("occupancy", "kills", "lifetimes", "shots_per_kill"):
            key, value = f"{run.label}/{field}", getattr(run, field)
            if key not in pooled:
                pooled[key] = value
            elif value.ndim == 2:
                pooled[key] = pooled[key] + value
            else:
                pooled[key] = np.concatenate([pooled[key], value])
    atomic_write(path, lambda f: np.savez_compressed(f, **pooled))
