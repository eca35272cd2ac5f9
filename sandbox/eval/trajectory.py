"""minJADE / minJFDE (SPEC §7): a movement policy rolled out autoregressively from logged
starts, against what the players really did.

The rollouts live in the SPEC's simplified world: no walls or floors (positions move in x, y
only and keep their start z), instant acceleration (a command's velocity applies for its whole
125 ms step) and no combat (who is alive, and every other input, comes from the log). Errors
are 2-D distances in world units.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from model.data.labels import CLASS_SPEED_FACTORS, max_speeds, trace_classes
from model.movement import HEADINGS, N_CLASSES, STAND_STILL
from simulator.constants import PLAYER_SLOTS
from simulator.trace import Trace

STEP_SECONDS = 0.125  # one model query
WINDOW_STEPS = 40  # 5 s windows
K = 6  # rollouts per window
REFERENCE_STRIDE = 8  # steps between the nearest-neighbour baseline's candidate windows (1 s)
_ONE_HOT = np.eye(N_CLASSES)


# (N_CLASSES, 2) x, y velocity of each class as a fraction of the weapon's max speed
CLASS_VELOCITY = HEADINGS * CLASS_SPEED_FACTORS[:, None]


@dataclass(frozen=True, eq=False)
class LoggedRound:
    """A trace with what rollouts read from it: alive players, each player's max speed and the
    ground-truth command (the label inferred from the recorded motion) at every tick."""

    trace: Trace
    alive: np.ndarray  # (T, 10) bool
    max_speed: np.ndarray  # (T, 10) units/s of the held weapon
    commands: np.ndarray  # (T, 10) movement class
    step_ticks: int  # ticks per 125 ms step

    @classmethod
    def from_trace(cls, trace: Trace) -> LoggedRound:
        step_ticks = trace.tick_rate * STEP_SECONDS
        if step_ticks != int(step_ticks):
            raise ValueError(
                f"a {trace.tick_rate} Hz trace has no tick every {STEP_SECONDS * 1000} ms"
            )
        return cls(trace, trace.alive, max_speeds(trace), trace_classes(trace), int(step_ticks))

    def ticks(self, start: int, steps: int = WINDOW_STEPS) -> np.ndarray:
        """(steps + 1,) log ticks of a window's steps."""
        return start + self.step_ticks * np.arange(steps + 1)

    def window_starts(self, stride: int, steps: int = WINDOW_STEPS) -> np.ndarray:
        """Start ticks every `stride` steps of the windows that fit in the log."""
        last = self.trace.n_ticks - 1 - steps * self.step_ticks
        return np.arange(0, last + 1, stride * self.step_ticks)


@dataclass(frozen=True)
class RolloutState:
    """What a policy sees at one step of k parallel rollouts of a window."""

    round: LoggedRound
    start: int  # log tick of the window start
    step: int  # steps taken so far
    positions: np.ndarray  # (k, 10, 3) rolled-out positions

    @property
    def tick(self) -> int:
        return self.start + self.step * self.round.step_ticks

    @property
    def alive(self) -> np.ndarray:
        return self.round.alive[self.tick]


# (k, 10, N_CLASSES) distributions, or (10, N_CLASSES) shared by all rollouts
Policy = Callable[[RolloutState], np.ndarray]


def sample(probs: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """One class per row of (..., N_CLASSES) unnormalised probabilities."""
    cdf = probs.cumsum(axis=-1)
    u = rng.random(probs.shape[:-1] + (1,)) * cdf[..., -1:]
    return np.minimum((cdf <= u).sum(axis=-1), N_CLASSES - 1)


def rollout(
    logged: LoggedRound,
    start: int,
    policy: Policy,
    k: int,
    rng: np.random.Generator,
    steps: int = WINDOW_STEPS,
) -> np.ndarray:
    """(k, steps + 1, 10, 3) positions of k sampled rollouts; players dead in the log stay put."""
    positions = np.repeat(logged.trace.positions[start][None], k, axis=0)
    path = [positions]
    for step in range(steps):
        state = RolloutState(logged, start, step, positions)
        probs = np.broadcast_to(policy(state), (k, PLAYER_SLOTS, N_CLASSES))
        velocity = CLASS_VELOCITY[sample(probs, rng)] * logged.max_speed[state.tick, :, None]
        positions = positions.copy()
        positions[..., :2] += velocity * STEP_SECONDS * state.alive[:, None]
        path.append(positions)
    return np.stack(path, axis=1)


def window_errors(logged: LoggedRound, start: int, paths: np.ndarray) -> tuple[float, float]:
    """(minJADE, minJFDE) of (k, steps + 1, 10, 3) rollouts; NaN without an alive player.
    A player counts from the window start while alive in the log; its final error is at its
    last alive step."""
    ticks = logged.ticks(start, paths.shape[1] - 1)
    truth = logged.trace.positions[ticks]
    on = logged.alive[ticks]
    counted = on[1:] & on[0]  # (steps, 10)
    players = counted.any(axis=0)
    if not players.any():
        return float("nan"), float("nan")
    dist = np.linalg.norm(paths[:, 1:, :, :2] - truth[None, 1:, :, :2], axis=-1)
    ade = (dist * counted).sum(axis=1)[:, players] / counted.sum(axis=0)[players]
    last = len(counted) - 1 - counted[::-1].argmax(axis=0)
    fde = dist[:, last, np.arange(PLAYER_SLOTS)][:, players]
    return float(ade.mean(axis=1).min()), float(fde.mean(axis=1).min())


def trajectory_errors(
    traces: Sequence[Trace],
    policy: Policy,
    k: int = K,
    stride: int = WINDOW_STEPS,
    seed: int = 0,
    steps: int = WINDOW_STEPS,
) -> np.ndarray:
    """(n_windows, 2) minJADE and minJFDE of every window starting each `stride` steps; each
    window's generator is seeded by (seed, trace index, start), so results do not depend on
    which other windows are evaluated."""
    out = []
    for i, trace in enumerate(traces):
        logged = LoggedRound.from_trace(trace)
        for start in logged.window_starts(stride, steps):
            rng = np.random.default_rng([seed, i, int(start)])
            out.append(window_errors(logged, start, rollout(logged, start, policy, k, rng, steps)))
    return np.array(out, dtype=float).reshape(-1, 2)


# --- baselines --------------------------------------------------------------------------------
def ground_truth(state: RolloutState) -> np.ndarray:
    """The command inferred from the log at this step (an upper bound for any policy here)."""
    return _ONE_HOT[state.round.commands[state.tick]]


def stand_still(state: RolloutState) -> np.ndarray:
    return np.broadcast_to(_ONE_HOT[STAND_STILL], (PLAYER_SLOTS, N_CLASSES))


def starting_command(state: RolloutState) -> np.ndarray:
    """The window's first logged command, held for the whole window."""
    return _ONE_HOT[state.round.commands[state.start]]


class NearestNeighbour:
    """Replays the logged commands of the reference windows whose start states are nearest:
    rollout i follows the i-th nearest window at the same bombsite. Start states compare slot
    by slot: the 2-D distance where both are alive, MISMATCH where only one is."""

    MISMATCH = 1000.0  # units

    def __init__(
        self, reference: Sequence[Trace], stride: int = REFERENCE_STRIDE, steps: int = WINDOW_STEPS
    ) -> None:
        xy, alive, site, commands = [], [], [], []
        for trace in reference:
            logged = LoggedRound.from_trace(trace)
            starts = logged.window_starts(stride, steps)
            windows = starts[:, None] + logged.step_ticks * np.arange(steps)
            xy.append(trace.positions[starts, :, :2])
            alive.append(logged.alive[starts])
            site.append(np.full(len(starts), trace.start.bombsite))
            commands.append(logged.commands[windows].astype(np.int8))
        if not xy:
            raise ValueError("the nearest-neighbour baseline needs reference traces")
        self._xy, self._alive = np.concatenate(xy), np.concatenate(alive)
        self._site, self._commands = np.concatenate(site), np.concatenate(commands)
        self._cached: tuple[LoggedRound, int, np.ndarray] | None = None

    def neighbours(self, logged: LoggedRound, start: int, k: int) -> np.ndarray:
        """(k,) indices of the nearest reference windows (repeated when there are fewer)."""
        candidates = np.flatnonzero(self._site == logged.trace.start.bombsite)
        if len(candidates) == 0:
            raise ValueError(f"no reference window at bombsite {logged.trace.start.bombsite}")
        xy, on = logged.trace.positions[start, :, :2], logged.alive[start]
        ref_on = self._alive[candidates]
        gap = np.linalg.norm(self._xy[candidates] - xy, axis=-1)
        cost = np.where(ref_on & on, gap, np.where(ref_on != on, self.MISMATCH, 0.0)).sum(axis=1)
        return np.resize(candidates[np.argsort(cost, kind="stable")[:k]], k)

    def __call__(self, state: RolloutState) -> np.ndarray:
        k = len(state.positions)
        cached = self._cached
        if cached is None or cached[0] is not state.round or cached[1] != state.start:
            cached = (state.round, state.start, self.neighbours(state.round, state.start, k))
            self._cached = cached
        return _ONE_HOT[self._commands[cached[2], state.step]]


# name -> policy from (reference traces, window steps)
BASELINES: dict[str, Callable[[Sequence[Trace], int], Policy]] = {
    "ground_truth": lambda reference, steps: ground_truth,
    "stand_still": lambda reference, steps: stand_still,
    "starting_command": lambda reference, steps: starting_command,
    "nearest_neighbour": lambda reference, steps: NearestNeighbour(reference, steps=steps),
}
