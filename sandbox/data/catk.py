"""Closed-loop fine-tuning data in the style of CAT-K (Zhang et al., 2025: closest among top-K).

A DAgger label comes from a shadow demonstrator whose hidden plan (route, start delay, waits)
is drawn afresh, independent of what the student did, so its labels in the student's states
are as uncertain as the plan (open-loop loss 2.4 on DAgger labels against 1.2 on the
teacher's own rounds). A CAT-K round instead plays the teacher's round from the same start
first, then lets the model drive from that start while it is pulled along the teacher's
recorded path: at every decision each player plays, among the model's K most likely classes,
the one whose predicted position 125 ms on lies closest to where the teacher's player was
then, and is labelled with the class that gets closest at the teacher's stature (or
standing still): the teacher's own class where that is nearly as good. The labels so carry
the plan the teacher actually had, and the states are the model's own, kept near the
teacher's by the top-K choice.

A player is labelled only while its teacher counterpart is alive 125 ms on and within
MAX_DEVIATION of it now; otherwise (the rounds' fights diverged) it plays the model's sample.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from model.data.labels import CLASS_SPEED_FACTORS, trace_classes
from model.movement import HEADINGS, N_CLASSES, STAND_STILL, decode, one_hot
from sandbox.agents.learned import LearnedMove
from simulator.constants import (
    ACCELERATE,
    DT,
    FRICTION,
    STOP_SPEED,
)
from simulator.sim import Simulator
from simulator.trace import Trace
from simulator.weapons import W_SPEED, WEAPON_NAMES, WEAPON_TABLE

from .dagger import LEARNED, StudentMove, relabelled
from .generate import new_round, round_seed, run_round
from .generate import play_round as teacher_round

AHEAD = 0.125  # s: the teacher's position this far on is the target of each decision
MAX_DEVIATION = 250.0  # units (ground plane) from the teacher's player beyond which no label
KEEP_TEACHER = 8.0  # units: the teacher's own class is the label when within this of the best
TIE = 2.0  # units: of the top-K classes this close to the best, the most likely is played
DEFAULT_SPEED = 250.0


WISH_DIRECTION, WISH_FACTOR = HEADINGS, CLASS_SPEED_FACTORS  # unit wish, speed share per class
JUMPS = np.array([decode(c).jump for c in range(N_CLASSES)])
STATURES = np.array([decode(c).stature if c else -1 for c in range(N_CLASSES)])


def predicted_positions(position, velocity, max_speed: float, ticks: int) -> np.ndarray:
    """(N_CLASSES, 2) where each class, held for `ticks`, puts a player on open ground: the
    simulator's friction and acceleration (simulator.physics) for every class at once, without
    collisions or jumps."""
    v = np.repeat(np.asarray(velocity[None, :2], dtype=np.float64), N_CLASSES, axis=0)
    wish = WISH_FACTOR * max_speed
    rate = np.where(WISH_FACTOR > 0, max_speed, 0.0)
    moved = np.zeros_like(v)
    for _ in range(ticks):
        speed = np.hypot(v[:, 0], v[:, 1])
        slowed = np.maximum(speed - np.maximum(speed, STOP_SPEED) * FRICTION * DT, 0.0)
        v *= np.where(speed < 0.1, 0.0, slowed / np.maximum(speed, 1e-9))[:, None]
        add = wish - np.sum(v * WISH_DIRECTION, axis=1)
        v += np.clip(np.minimum(ACCELERATE * DT * rate, add), 0.0, None)[:, None] * WISH_DIRECTION
        moved += v * DT
    return position[:2] + moved


def max_speed(weapon: str) -> float:
    if weapon in WEAPON_NAMES:
        return float(WEAPON_TABLE[WEAPON_NAMES.index(weapon), W_SPEED])
    return DEFAULT_SPEED


class CatkMove(StudentMove):
    """The movement source of a CAT-K round (module docstring): plays the closest of the
    model's top_k classes to the teacher's path and labels every player it can."""

    def __init__(self, learned, teacher: Trace, top_k: int, rng: np.random.Generator):
        if not 1 <= top_k <= N_CLASSES:
            raise ValueError(f"top_k must lie in 1..{N_CLASSES}, got {top_k}")
        super().__init__(learned, rng)
        self.top_k = top_k
        self.ahead = int(round(AHEAD * teacher.tick_rate))
        self.teacher_position = teacher.positions[:, :, :2]
        self.teacher_alive = teacher.alive
        self.teacher_class = trace_classes(teacher)

    def query(self, view) -> dict[str, np.ndarray]:
        student = self.learned.query(view)
        obs = view.obs
        then = obs.tick + self.ahead
        labels = self.labels_at(obs.tick)
        out = {}
        for name, dist in student.items():
            slot = view.slot(name)
            if not self._followed(obs, slot, then):
                out[name] = dist
                continue
            speed = max_speed(obs.weapon[slot])
            predicted = predicted_positions(
                obs.position[slot], obs.velocity[slot], speed, self.ahead
            )
            error = np.linalg.norm(predicted - self.teacher_position[then, slot], axis=1)
            teacher = int(self.teacher_class[then, slot])
            error = np.where(JUMPS[teacher] == JUMPS, error, np.inf)  # jump when it jumped
            error[STAND_STILL] = np.linalg.norm(
                predicted[STAND_STILL] - self.teacher_position[then, slot]
            )
            out[name] = one_hot(self._closest_likely(dist, error))
            labels[slot] = self._label(error, teacher)
        return out

    def _followed(self, obs, slot: int, then: int) -> bool:
        """Whether the player has a teacher counterpart to follow at this decision."""
        if then >= len(self.teacher_alive) or not self.teacher_alive[then, slot]:
            return False
        now = min(obs.tick, len(self.teacher_alive) - 1)
        gap = np.linalg.norm(obs.position[slot, :2] - self.teacher_position[now, slot])
        return bool(gap <= MAX_DEVIATION)

    def _closest_likely(self, dist: np.ndarray, error: np.ndarray) -> int:
        """Of the model's top_k classes, the most likely within TIE of the closest to the
        teacher's path (classes that jump where the teacher did not are not played unless
        nothing else is in the top_k)."""
        top = np.argsort(dist)[::-1][: self.top_k]
        if not np.isfinite(error[top]).any():
            return int(top[0])
        near = error[top] <= error[top].min() + TIE
        return int(top[np.argmax(near)])

    @staticmethod
    def _label(error: np.ndarray, teacher: int) -> int:
        """The class closest to the teacher's path at the teacher's stature (or standing
        still); the teacher's own class where it is within KEEP_TEACHER of that. Of all
        statures the closest is mostly a run (a player that lags must catch up), which taught
        the model to run where the teacher walks near enemies."""
        if decode(teacher).moving:
            keep = STATURES[teacher] == STATURES
            keep[STAND_STILL] = True
            error = np.where(keep, error, np.inf)
        best = int(np.argmin(error))
        return teacher if error[teacher] <= error[best] + KEEP_TEACHER else best


def play_round(
    round_id: str, start, styles: tuple[str, str], checkpoint: Path, top_k: int
) -> tuple[Simulator, CatkMove]:
    """The teacher's round from this start, then the model's round pulled along it."""
    teacher, _ = teacher_round(round_id, start, styles)
    sim, agents = new_round(round_id, start, LEARNED, {LEARNED: {"checkpoint": checkpoint}})
    rng = np.random.default_rng(round_seed(round_id)).spawn(2)
    learned = LearnedMove(sim.world, rng[0], checkpoint)
    mover = CatkMove(learned, teacher.trace(), top_k, rng[1])
    agents.replace_source(LEARNED, mover)
    run_round(sim, agents)
    return sim, mover


def labelled_round(
    round_id: str, start, styles: tuple[str, str], checkpoint: Path, top_k: int = 3
) -> tuple:
    """A CAT-K round's samples (tokens by curation, labels toward the teacher's path) and its
    manifest entry (sandbox.data.generate's `play`)."""
    sim, mover = play_round(round_id, start, styles, checkpoint, top_k)
    info = {"labels": "closest to the teacher's path (CAT-K)", "top_k": top_k}
    return relabelled(sim, mover, checkpoint, info)
