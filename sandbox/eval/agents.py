"""Agent configurations under evaluation: `--agents mlmove,rulemove,noattn=mlmove@ckpt.pt`.

Each item is [LABEL=]SOURCE[@CHECKPOINT][?temperature=T]. The label names the configuration
in the report and its trace folder; by default it is the source, or SOURCE-<checkpoint stem>
with a checkpoint, plus -tT with a temperature. A checkpoint (the ablations and size variants
of Tables 7.3 and 7.5) and a sampling temperature (how the distribution over movement
classes is sharpened before sampling) are only meaningful for the learned source.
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

    @property
    def spec(self) -> str:
        """The canonical text of this configuration (stored so a resumed run can check it)."""
        where = f"@{self.checkpoint}" if self.checkpoint else ""
        sharpen = f"?temperature={self.temperature:g}" if self.temperature is not None else ""
        return f"{self.label}={self.source}{where}{sharpen}"

    def source_options(self) -> dict[str, dict]:
        """AgentSystem source_options for every player on this configuration."""
        options = {"checkpoint": self.checkpoint, "temperature": self.temperature}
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
    temperature = _temperature(item, query) if query else None
    if temperature is not None and source != LEARNED:
        raise EvalError(f"{item!r}: only {LEARNED} takes sampling options (?temperature=T)")
    default = f"{source}-{path.stem}" if path else source
    label = label.strip() or default + (f"-t{temperature:g}" if temperature is not None else "")
    if not _LABEL.fullmatch(label) or label in RESERVED:
        raise EvalError(
            f"bad label {label!r} in {item!r}: use letters, digits, '_', '.', '-' "
            f"(none of {', '.join(RESERVED)}), e.g. noattn={LEARNED}@/path/best.pt"
        )
    return AgentConfig(label, source, path, temperature)


def _temperature(item: str, query: str) -> float:
    key, _, value = query.partition("=")
    if key.strip() != "temperature":
        raise EvalError(f"{item!r}: unknown option {key.strip()!r}; allowed: temperature")
    try:
        temperature = float(value)
    except ValueError:
        temperature = float("nan")
    if not (math.isfinite(temperature) and temperature > 0):
        raise EvalError(f"{item!r}: temperature must be a positive number, got {value!r}")
    return temperature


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
