"""The metric registry, in the style of waymax: every metric maps (traces under test, reference
traces, options) to a MetricResult, a value array with a validity mask of the same shape, so
callers aggregate only what is defined (an EMD with an empty side, a window without players)."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from simulator.constants import ROUND_TIME
from simulator.map import Map
from simulator.trace import Trace

from .trajectory import WINDOW_STEPS, K, Policy


@dataclass(frozen=True)
class MetricResult:
    value: np.ndarray
    valid: np.ndarray

    def __post_init__(self) -> None:
        value = np.asarray(self.value, dtype=float)
        valid = np.asarray(self.valid, dtype=bool) & np.isfinite(value)
        if valid.shape != value.shape:
            raise ValueError(f"mask shape {valid.shape} differs from value shape {value.shape}")
        object.__setattr__(self, "value", value)
        object.__setattr__(self, "valid", valid)

    @classmethod
    def of(cls, value, valid=True) -> MetricResult:
        """A result whose mask defaults to 'every finite entry'."""
        value = np.asarray(value, dtype=float)
        return cls(value, np.broadcast_to(np.asarray(valid, dtype=bool), value.shape))

    def summary(self) -> Summary:
        """Median ± IQR over the valid entries (configurations, windows, rounds)."""
        return median_iqr(self.value[self.valid])


@dataclass(frozen=True)
class Summary:
    median: float
    iqr: float
    n: int  # entries summarised

    def __str__(self) -> str:
        return f"{self.median:.3g} ± {self.iqr:.2g}"


def median_iqr(values: np.ndarray) -> Summary:
    values = np.asarray(values, dtype=float).ravel()
    if len(values) == 0:
        return Summary(float("nan"), float("nan"), 0)
    q1, q2, q3 = np.percentile(values, [25, 50, 75])
    return Summary(float(q2), float(q3 - q1), len(values))


def over_runs(results: Sequence[MetricResult]) -> Summary:
    """Median ± IQR of one metric over repeated runs (pooling the valid entries of each)."""
    return median_iqr(np.concatenate([r.value[r.valid].ravel() for r in results]))


@dataclass(frozen=True)
class MetricOptions:
    world: Map
    policy: str | Policy | None = None  # for minJADE/minJFDE: a BASELINES name or a Policy
    k: int = K
    window_steps: int = WINDOW_STEPS
    window_stride: int = WINDOW_STEPS  # steps between window starts
    seed: int = 0
    lifetime_cap: float = ROUND_TIME


MetricFn = Callable[[Sequence[Trace], Sequence[Trace], MetricOptions], MetricResult]
METRICS: dict[str, MetricFn] = {}


def register(name: str) -> Callable[[MetricFn], MetricFn]:
    def add(fn: MetricFn) -> MetricFn:
        if name in METRICS:
            raise ValueError(f"metric {name!r} is already registered")
        METRICS[name] = fn
        return fn

    return add


def evaluate(
    traces: Sequence[Trace],
    reference: Sequence[Trace],
    options: MetricOptions,
    names: Sequence[str] | None = None,
) -> dict[str, MetricResult]:
    """Every registered metric (or the named ones) of one run."""
    unknown = set(names or ()) - set(METRICS)
    if unknown:
        raise KeyError(f"unknown metric(s) {sorted(unknown)}; registered: {sorted(METRICS)}")
    return {n: METRICS[n](traces, reference, options) for n in names or METRICS}
