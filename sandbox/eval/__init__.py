"""The evaluation suite's metrics (SPEC §7): a registry of functions from (traces under test,
reference traces, options) to a value with a validity mask."""

from . import metrics as _metrics  # noqa: F401  (registers the metrics)
from .registry import (
    METRICS,
    MetricOptions,
    MetricResult,
    Summary,
    evaluate,
    median_iqr,
    over_runs,
    register,
)
from .trajectory import BASELINES, Policy, RolloutState

__all__ = [
    "BASELINES",
    "METRICS",
    "MetricOptions",
    "MetricResult",
    "Policy",
    "RolloutState",
    "Summary",
    "evaluate",
    "median_iqr",
    "over_runs",
    "register",
]
