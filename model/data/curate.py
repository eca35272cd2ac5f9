"""From a trace (128 Hz) to training samples (16 Hz): player tokens and movement labels.

The post-plant part of a round is kept while a CT lives. The dissertation (§4.1) also cut
it when the last T died; we keep those states, because the agent must still retake then
(walk to the bomb and defuse) and a model that never saw them stands still. Labels come
from positions and velocities (labels.py), never from the recorded keys, so imported real
games and our own traces are labelled alike.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from model import features as F
from simulator.constants import EYE_CROUCHED, EYE_STANDING, PLAYER_SLOTS, SITE_NAMES, SLOT_NAMES
from simulator.map import Map
from simulator.sight import enemy_visibility
from simulator.trace import Trace, TraceError

from .labels import MISSING, SAMPLE_RATE, horizon_labels, trace_classes


class CurationError(ValueError):
    """A trace that cannot become samples (wrong map, missing fields); names the problem."""


@dataclass
class Samples:
    raw: np.ndarray  # (S, 10, N_RAW) float32 (features.expand makes model tokens)
    labels: np.ndarray  # (S, 10, 3) int16, MISSING where masked
    alive: np.ndarray  # (S, 10) bool
    tick: np.ndarray  # (S,) int32 trace tick of each sample
    flags: np.ndarray  # (S, 10, len(STATE_FLAGS)) bool (features.state_flags)

    def __len__(self) -> int:
        return len(self.tick)


def curate(trace: Trace, world: Map, strategy: int = 1) -> Samples:
    """Samples of one round; strategy 1 = push (all simulator rounds), 0 = save."""
    meta = trace.meta
    if meta.get("map", "de_dust2") != "de_dust2":
        raise CurationError(f"trace is on map {meta.get('map')!r}; only de_dust2 is supported")
    try:
        start = trace.start
        site = SITE_NAMES.index(start.bombsite)
    except (TraceError, ValueError) as exc:
        raise CurationError(str(exc)) from exc
    time_left, bomb = start.time_left, start.bomb(world)
    rate = trace.tick_rate
    if rate % SAMPLE_RATE:
        raise CurationError(f"trace tick rate {rate} is not a multiple of {SAMPLE_RATE} Hz")
    step = rate // SAMPLE_RATE
    n_ticks = trace.n_ticks
    alive_t = trace.alive
    is_t = trace.column("team") == 1
    offense = (alive_t & ~is_t).any(axis=1)
    # post-plant with a living CT: keep the leading stretch where that holds (also once every T
    # is dead, as the CTs must still walk to the bomb and defuse)
    end = int(np.argmin(offense)) if not offense.all() else len(offense)
    ticks = np.arange(0, end, step)
    if len(ticks) == 0:
        return _empty()
    times = ticks / rate
    elapsed = F.ROUND_TIME - time_left + times
    shot, hurt = _event_flags(trace, n_ticks)
    since_shot = F.seconds_since(shot, np.arange(n_ticks) / rate)[ticks]
    since_hurt = F.seconds_since(hurt, np.arange(n_ticks) / rate)[ticks]
    pos = trace.positions[ticks]
    alive = alive_t[ticks]
    crouch = trace.column("duck")[ticks] >= 0.5
    yaw, pitch = trace.column("yaw")[ticks], trace.column("pitch")[ticks]
    los, fov = enemy_visibility(world, pos, crouch, yaw, alive, is_t[ticks])
    since = np.stack(
        [
            since_shot,
            since_hurt,
            F.seconds_since(los.any(axis=2), times),
            F.seconds_since((los & fov).any(axis=2), times),
            F.seconds_since((los & fov.transpose(0, 2, 1)).any(axis=2), times),
        ],
        axis=-1,
    )
    eye = np.where(crouch, EYE_CROUCHED, EYE_STANDING)
    crosshair = F.crosshair_angles(pos, eye, yaw, pitch, alive, is_t[ticks])
    raw = F.raw_tokens(
        pos,
        alive,
        is_t[ticks],
        np.full(len(ticks), site),
        elapsed,
        crosshair,
        since,
        np.full(len(ticks), strategy),
        np.broadcast_to(bomb, (len(ticks), 3)),
    )
    defusing = trace.column("defusing")[ticks] == 1
    flags = F.state_flags(trace.column("walking")[ticks] == 1, crouch, defusing)
    labels = _labels(trace, ticks, alive, rate)
    return Samples(raw, labels, alive, ticks.astype(np.int32), flags)


def _labels(trace: Trace, ticks: np.ndarray, alive: np.ndarray, rate: int) -> np.ndarray:
    classes = trace_classes(trace)[ticks]
    # a defusing player's movement is the behaviour tree's (rooted on the bomb), not the
    # movement policy's: no label, or the model learns to stand still wherever bombs lie
    defusing = trace.column("defusing")[ticks] == 1
    labels = horizon_labels(classes, alive & ~defusing)
    dropped = (labels == MISSING).any(axis=-1)  # a sample needs all three labels
    labels[dropped] = MISSING
    return labels.astype(np.int16)


def _event_flags(trace: Trace, n_ticks: int) -> tuple[np.ndarray, np.ndarray]:
    """(T, 10) shooter-fired and target-hurt flags from the trace's events, at the tick each is
    known (features.known_at: live play cannot see an event in the observation of its tick)."""
    shot = np.zeros((n_ticks, PLAYER_SLOTS), dtype=bool)
    hurt = np.zeros_like(shot)
    for e in trace.events:
        tick = F.known_at(int(e["tick"]))
        if 0 <= tick < n_ticks:
            if e["kind"] == "shoot":
                shot[tick, SLOT_NAMES.index(e["source"])] = True
            elif e["kind"] == "hurt":
                hurt[tick, SLOT_NAMES.index(e["target"])] = True
    return shot, hurt


def _empty() -> Samples:
    return Samples(
        np.zeros((0, PLAYER_SLOTS, F.N_RAW), np.float32),
        np.zeros((0, PLAYER_SLOTS, 3), np.int16),
        np.zeros((0, PLAYER_SLOTS), bool),
        np.zeros(0, np.int32),
        np.zeros((0, PLAYER_SLOTS, len(F.STATE_FLAGS)), bool),
    )
