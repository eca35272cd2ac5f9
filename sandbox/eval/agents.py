"""Agent configurations under evaluation: `--agents mlmove,rulemove,noattn=mlmove@ckpt.pt`.

Each item is [LABEL=]SOURCE[@CHECKPOINT][?OPTION=VALUE[&...]] with the sampling options
temperature=T, hold=K, endgame_temperature=E, stature_hold=K, move_hold=K and
prior_scale=S. The label
names the configuration in the report and its trace folder; by default it is the source, or
SOURCE-<checkpoint stem> with a checkpoint, plus -tT with a temperature, -hK with a hold, -eE
with an endgame temperature, -sK with a stature hold, -mK with a move hold and -pS with a
prior scale.
A checkpoint (the ablations and size variants of Tables 7.3 and 7.5), a sampling temperature
(how the distribution over movement classes is sharpened before sampling), a hold (mean
decisions a player keeps its sampling quantile, LearnedMove) and an endgame temperature (the
temperature once every T is dead), a stature hold (mean moving decisions a player keeps
its stature quantile) and a move hold (mean decisions a player keeps its quantile for
standing or moving; both LearnedMove) and a prior scale (a multiple of a route prior's
bonuses) are only meaningful for the learned source.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from pathlib import Path

from sandbox.agents import playable_sources

from .trajectory import BASELINES

LEARNED = "mlmove"
REFERENCE = "reference"  # the label of the reference traces
RESERVED = (REFERENCE, *BASELINES)  # names the report already uses
_LABEL = re.compile(r"[A-Za-z0-9][A-Za-z0-9_.-]*")


class EvalError(ValueError):
    """Bad evaluation input (agents, scenarios, reference, output folder); names what is
    allowed."""


@dataclass(frozen=True)
class AgentConfig:
    label: str
    source: str
    checkpoint: Path | None = None
    temperature: float | None = None  # None: the learned source's default
    hold: float | None = None  # None: a fresh draw every decision
    endgame_temperature: float | None = None  # None: temperature once every T is dead too
    stature_hold: float | None = None  # None: each moving decision's stature drawn afresh
    move_hold: float | None = None  # None: standing or moving drawn afresh every decision
    prior_scale: float | None = None  # None: the route prior's bonuses as trained

    @property
    def spec(self) -> str:
        """The canonical text of this configuration (stored so a resumed run can check it)."""
        where = f"@{self.checkpoint}" if self.checkpoint else ""
        sampling = "&".join(f"{k}={v:g}" for k, v in self.sampling().items())
        return f"{self.label}={self.source}{where}" + (f"?{sampling}" if sampling else "")

    def sampling(self) -> dict[str, float]:
        """The sampling options given (temperature, the holds, endgame_temperature)."""
        options = {
            "temperature": self.temperature,
            "hold": self.hold,
            "endgame_temperature": self.endgame_temperature,
            "stature_hold": self.stature_hold,
            "move_hold": self.move_hold,
            "prior_scale": self.prior_scale,
        }
        return {k: v for k, v in options.items() if v is not None}

    def source_options(self) -> dict[str, dict]:
        """AgentSystem source_options for every player on this configuration."""
        options = {"checkpoint": self.checkpoint, **self.sampling()}
        options = {k: v for k, v in options.items() if v is not None}
        return {self.source: options} if options else {}


def check_checkpoints(configs: list[AgentConfig]) -> None:
    """Load every configuration's checkpoint once (a CheckpointError names a bad one), so a
    damaged file fails the run before its rounds are played."""
    from model.train import load_model

    for path in {c.checkpoint for c in configs if c.checkpoint is not None}:
        load_model(path)


def parse_agent(item: str) -> AgentConfig:
    head, _, query = item.partition("?")
    label, sep, rest = head.partition("=")
    if not sep or "@" in label:  # no label (a checkpoint path may hold an "=")
        label, rest = "", head
    source, _, checkpoint = rest.partition("@")
    source = source.strip()
    if source not in playable_sources():
        raise EvalError(
            f"unknown agent source {source!r} in {item!r}; allowed: {', '.join(playable_sources())}"
        )
    path = None
    if checkpoint:
        if source != LEARNED:
            raise EvalError(f"{item!r}: only {LEARNED} takes a checkpoint (@PATH)")
        path = Path(checkpoint).expanduser().resolve()
        if not path.is_file():
            raise EvalError(f"{item!r}: checkpoint {path} is not a file")
    sampling = _sampling(item, query) if query else {}
    if sampling and source != LEARNED:
        raise EvalError(f"{item!r}: only {LEARNED} takes sampling options (?temperature=T&hold=K)")
    default = f"{source}-{path.stem}" if path else source
    suffix = "".join(f"-{k[0]}{v:g}" for k, v in sampling.items())
    label = label.strip() or default + suffix
    if not _LABEL.fullmatch(label) or label in RESERVED:
        raise EvalError(
            f"bad label {label!r} in {item!r}: use letters, digits, '_', '.', '-' "
            f"(none of {', '.join(RESERVED)}), e.g. noattn={LEARNED}@/path/best.pt"
        )
    return AgentConfig(label, source, path, **sampling)


_SAMPLING = {  # option: (valid, what is allowed)
    "temperature": (lambda x: x > 0, "a positive number"),
    "hold": (lambda x: x >= 1, "a number of decisions, at least 1"),
    "endgame_temperature": (lambda x: x > 0, "a positive number"),
    "stature_hold": (lambda x: x >= 1, "a number of moving decisions, at least 1"),
    "move_hold": (lambda x: x >= 1, "a number of decisions, at least 1"),
    "prior_scale": (lambda x: x > 0, "a positive number"),
}


def _sampling(item: str, query: str) -> dict[str, float]:
    """temperature=T&hold=K&... → {name: value}, in _SAMPLING's order."""
    given = {}
    for part in query.split("&"):
        key, _, value = (x.strip() for x in part.partition("="))
        if key not in _SAMPLING:
            raise EvalError(f"{item!r}: unknown option {key!r}; allowed: {', '.join(_SAMPLING)}")
        valid, allowed = _SAMPLING[key]
        try:
            number = float(value)
        except ValueError:
            number = float("nan")
        if not (math.isfinite(number) and valid(number)):
            raise EvalError(f"{item!r}: {key} must be {allowed}, got {value!r}")
        given[key] = number
    return {k: given[k] for k in _SAMPLING if k in given}


NOISE_FLOOR = AgentConfig("demonstrator", "demonstrator")


def with_noise_floor(configs: list[AgentConfig]) -> tuple[list[AgentConfig], AgentConfig]:
    """The configurations plus the demonstrator with other seeds than the generated
    reference's (the noise floor: how far the teacher is from itself), unless one is listed."""
    for c in configs:
        if c.source == NOISE_FLOOR.source:
            return configs, c
    if any(c.label == NOISE_FLOOR.label for c in configs):
        raise EvalError(f"label {NOISE_FLOOR.label!r} is kept for the noise floor; rename it")
    return [*configs, NOISE_FLOOR], NOISE_FLOOR


def parse_agents(text: str) -> list[AgentConfig]:
    """Comma-separated configurations with distinct labels."""
    configs = [parse_agent(item.strip()) for item in text.split(",") if item.strip()]
    if not configs:
        choices = ", ".join(playable_sources())
        raise EvalError(f"--agents lists no configuration; give some of {choices}")
    labels = [c.label for c in configs]
    repeated = sorted({x for x in labels if labels.count(x) > 1})
    if repeated:
        raise EvalError(
            f"configuration label(s) {repeated} repeat; name them apart with LABEL=SOURCE@PATH"
        )
    return configs
