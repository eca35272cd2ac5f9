"""DAgger (Ross et al., 2011) for the movement model: the model drives, the demonstrator labels.

Behaviour cloning only sees the states its teacher visits; in closed loop small errors take
the model elsewhere, where it never learned what to do. The teacher here is a program, so it
can be asked. A DAgger round starts like a data-generation round (a StartMix draw, each team's
demonstrator style drawn from datagen.STYLES) and every player moves by the learned model (or,
with probability `expert_share` per decision, by the teacher), while a ShadowDemonstrator per
team, queried at every decision on the same TeamView, says what it would do.

The round's trace is curated as usual, so the tokens are exactly those of behaviour-cloning
data, and its labels are replaced by the shadow's: at a 16 Hz sample, the label at horizon h
is the shadow's latest decision at or before t + h × 125 ms, as the demonstrator's own command
persists between its decisions in self-play. Positions where curation masks a label (dead,
past the end) stay masked. Rounds go into a dataset of their own; `mlmove model train BC DAGGER...`
trains on the aggregate.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import numpy as np

from model.data.curate import Samples, curate
from model.data.labels import HORIZONS, MISSING, SAMPLE_RATE
from model.movement import N_CLASSES, one_hot
from sandbox.agents.demonstrator import ShadowDemonstrator
from sandbox.agents.learned import LearnedMove
from sandbox.agents.source import MovementSource
from simulator.constants import PLAYER_SLOTS
from simulator.sim import Simulator

from .generate import THINK_EVERY, demonstrator_config, new_round, round_seed, run_round

LEARNED = "mlmove"


class StudentMove(MovementSource):
    """A learned model drives every player while something else says what the teacher would
    do: `decisions` holds that label for every player at every decision (tick -> (10,)
    class, MISSING where there is none). DAgger and CAT-K rounds differ in where the label
    comes from and which class is played."""

    shared_across_teams = True

    def __init__(self, learned, rng: np.random.Generator):
        super().__init__(learned.world, rng)
        self.learned = learned
        self.decisions: dict[int, np.ndarray] = {}

    def reset(self) -> None:
        self.learned.reset()
        self.decisions = {}

    def observe(self, obs) -> None:
        self.learned.observe(obs)

    def model_distribution(self, slot: int) -> np.ndarray:
        return self.learned.model_distribution(slot)

    @property
    def acting_horizon(self) -> int:
        return self.learned.acting_horizon

    def labels_at(self, tick: int) -> np.ndarray:
        """This decision's (10,) labels, to fill in."""
        return self.decisions.setdefault(tick, np.full(PLAYER_SLOTS, MISSING))


class DaggerMove(StudentMove):
    """The movement source of a DAgger round: answers with the learned model's distribution
    (or, at rate expert_share, the shadow's choice) and labels every player at every decision
    with the shadow's choice."""

    def __init__(self, learned, shadows: dict, rng: np.random.Generator, expert_share: float):
        if not 0.0 <= expert_share <= 1.0:
            raise ValueError(f"expert_share must lie in 0..1, got {expert_share}")
        super().__init__(learned, rng)
        self.shadows, self.expert_share = shadows, expert_share

    def reset(self) -> None:
        super().reset()
        for shadow in self.shadows.values():
            shadow.reset()

    def query(self, view) -> dict[str, np.ndarray]:
        student = self.learned.query(view)
        chosen = self.labels_at(view.obs.tick)
        out = {}
        for name, dist in self.shadows[view.team].query(view).items():
            p = np.asarray(dist, dtype=np.float64)
            cls = int(self.rng.choice(N_CLASSES, p=p / p.sum()))  # as self-play samples it
            chosen[view.slot(name)] = cls
            expert = self.rng.random() < self.expert_share
            out[name] = one_hot(cls) if expert else student[name]
        return out


def shadow_labels(
    samples: Samples, decisions: dict[int, np.ndarray], rate: int, acting_horizon: int = 0
) -> np.ndarray:
    """(S, 10, 3) labels: per sample and horizon the shadow's latest decision at or before
    that time; MISSING where curation masked the label or the shadow was not asked.
    acting_horizon: the horizon the model executes (ModelConfig.acting_horizon) is labelled
    with the decision at the sample's time, the others as many steps before or after it: a
    motion model acts on t + 125 ms, whose label in self-play is the velocity that the command
    chosen at t produces."""
    ticks = np.array(sorted(decisions))
    chosen = np.stack([decisions[t] for t in ticks]) if len(ticks) else None
    labels = np.full(samples.labels.shape, MISSING, dtype=np.int16)
    if chosen is None:
        return labels
    step = rate // SAMPLE_RATE
    for h, ahead in enumerate(HORIZONS):
        ahead -= HORIZONS[acting_horizon]
        at = np.searchsorted(ticks, samples.tick + ahead * step, side="right") - 1
        found = np.where(at[:, None] >= 0, chosen[np.maximum(at, 0)], MISSING)
        labels[:, :, h] = found
    labels[samples.labels == MISSING] = MISSING
    return labels


def play_round(
    round_id: str,
    start,
    styles: tuple[str, str],
    checkpoint: Path,
    expert_share: float = 0.0,
    rules: Mapping | None = None,
) -> tuple[Simulator, DaggerMove]:
    """One round driven by the learned model with a shadow demonstrator per team (with rules
    as generate.demonstrator_config takes them)."""
    sim, agents = new_round(round_id, start, LEARNED, {LEARNED: {"checkpoint": checkpoint}})
    world = sim.world
    rng = np.random.default_rng(round_seed(round_id)).spawn(4)
    shadows = {
        team: ShadowDemonstrator(world, r, demonstrator_config(style, rules))
        for team, style, r in zip(("CT", "T"), styles, rng[:2], strict=True)
    }
    learned = LearnedMove(world, rng[2], checkpoint)
    mover = DaggerMove(learned, shadows, rng[3], expert_share)
    agents.replace_source(LEARNED, mover)
    run_round(sim, agents)
    return sim, mover


def labelled_round(
    round_id: str,
    start,
    styles: tuple[str, str],
    checkpoint: Path,
    expert_share: float = 0.0,
    rules: Mapping | None = None,
) -> tuple[Samples, dict]:
    """A DAgger round's samples (tokens by curation, labels by the shadow) and its manifest
    entry (datagen.generate's `play`)."""
    sim, mover = play_round(round_id, start, styles, checkpoint, expert_share, rules)
    info = {"labels": "shadow demonstrator", "expert_share": expert_share, **(rules or {})}
    return relabelled(sim, mover, checkpoint, info)


def relabelled(sim: Simulator, mover: StudentMove, checkpoint: Path, info: dict):
    """A student-driven round's samples, labelled by mover.decisions, and its manifest entry."""
    trace = sim.trace()
    samples = curate(trace, sim.world)
    samples.labels = shadow_labels(samples, mover.decisions, trace.tick_rate, mover.acting_horizon)
    info = {
        "ticks": sim.tick,
        "result": sim.result.reason,
        "think_every": THINK_EVERY,
        "checkpoint": str(checkpoint),
        **info,
    }
    return samples, info
