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
from simulator import layout as L
from simulator.constants import EYE_CROUCHED, EYE_STANDING
from simulator.map import Map
from simulator.scenario import ScenarioError, snap_to_mesh
from simulator.sight import enemy_visibility
from simulator.trace import Trace
from simulator.weapons import W_SPEED, WEAPON_TABLE

from .labels import MISSING, SAMPLE_RATE, horizon_labels, jumps_ahead, movement_classes


class CurationError(ValueError):
    """A trace that cannot become samples (wrong map, missing fields); names the problem."""


@dataclass
class Samples:
    raw: np.ndarray  # (S, 10, N_RAW) float32 (features.expand makes model tokens)
    labels: np.ndarray  # (S, 10, 3) int16, MISSING where masked
    alive: np.ndarray  # (S, 10) bool
    tick: np.ndarray  # (S,) int32 trace tick of each sample

    def __len__(self) -> int:
        return len(self.tick)


def curate(trace: Trace, world: Map, strategy: int = 1) -> Samples:
    """Samples of one round; strategy 1 = push (all simulator rounds), 0 = save."""
    meta = trace.meta
    if meta.get("map", "de_dust2") != "de_dust2":
        raise CurationError(f"trace is on map {meta.get('map')!r}; only de_dust2 is supported")
    try:
        scenario = meta["scenario"]
        site = {"A": 0, "B": 1}[scenario["bombsite"]]
        time_left = float(scenario.get("time_left", F.ROUND_TIME))
        bomb = bomb_position(world, scenario)
    except (KeyError, TypeError, ValueError) as exc:
        raise CurationError(
            f"trace metadata lacks the scenario's bombsite/time/bomb position: {exc!r}"
        ) from exc
    rate = int(meta.get("tick_rate", 128))
    if rate % SAMPLE_RATE:
        raise CurationError(f"trace tick rate {rate} is not a multiple of {SAMPLE_RATE} Hz")
    step = rate // SAMPLE_RATE
    pf, pi = trace.pf, trace.pi
    alive_t = (pi[:, :, L.ALIVE] == 1) & (pi[:, :, L.PRESENT] == 1)
    is_t = pi[:, :, L.TEAM] == 1
    offense = (alive_t & ~is_t).any(axis=1)
    # post-plant with a living CT: keep the leading stretch where that holds (also once every T
    # is dead, as the CTs must still walk to the bomb and defuse)
    end = int(np.argmin(offense)) if not offense.all() else len(offense)
    ticks = np.arange(0, end, step)
    if len(ticks) == 0:
        return _empty()
    times = ticks / rate
    elapsed = F.ROUND_TIME - time_left + times
    shot, hurt = _event_flags(trace, len(pf))
    since_shot = F.seconds_since(shot, np.arange(len(pf)) / rate)[ticks]
    since_hurt = F.seconds_since(hurt, np.arange(len(pf)) / rate)[ticks]
    pos = pf[ticks][:, :, L.X : L.Z + 1]
    alive = alive_t[ticks]
    crouch = pf[ticks][:, :, L.DUCK] >= 0.5
    yaw, pitch = pf[ticks][:, :, L.YAW], pf[ticks][:, :, L.PITCH]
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
    return Samples(raw, _labels(trace, ticks, alive, rate), alive, ticks.astype(np.int32))


def bomb_position(world: Map, scenario: dict) -> np.ndarray:
    """Where the bomb lies, as the simulator places it: the scenario's position (default the
    site's plant spot) on its floor; an imported position off our mesh stays as recorded."""
    given = scenario.get("bomb_position")
    point = world.plant_position(scenario["bombsite"]) if given is None else given
    point = np.asarray(point, dtype=np.float64)
    if point.shape != (3,) or not np.isfinite(point).all():
        raise ValueError(f"bomb_position {given!r} is not three numbers")
    try:
        return snap_to_mesh(world, "bomb_position", point)
    except ScenarioError:
        return point


def _labels(trace: Trace, ticks: np.ndarray, alive: np.ndarray, rate: int) -> np.ndarray:
    pf, pi = trace.pf, trace.pi
    jumping = jumps_ahead(pf[:, :, L.VZ], rate)[ticks]
    at = pf[ticks]
    max_speed = WEAPON_TABLE[pi[ticks][:, :, L.WEAPON], W_SPEED]
    classes = movement_classes(
        at[:, :, L.VX : L.VZ + 1],
        max_speed,
        pi[ticks][:, :, L.WALKING] == 1,
        at[:, :, L.DUCK] >= 0.5,
        pi[ticks][:, :, L.ON_GROUND] == 0,
        jumping,
    )
    # a defusing player's movement is the behaviour tree's (rooted on the bomb), not the
    # movement policy's: no label, or the model learns to stand still wherever bombs lie
    defusing = pi[ticks][:, :, L.DEFUSING] == 1
    labels = horizon_labels(classes, alive & ~defusing)
    dropped = (labels == MISSING).any(axis=-1)  # a sample needs all three labels
    labels[dropped] = MISSING
    return labels.astype(np.int16)


def _event_flags(trace: Trace, n_ticks: int) -> tuple[np.ndarray, np.ndarray]:
    """(T, 10) shooter-fired and target-hurt flags from the trace's events, at the tick each is
    known (features.known_at: live play cannot see an event in the observation of its tick)."""
    shot = np.zeros((n_ticks, L.PLAYER_SLOTS), dtype=bool)
    hurt = np.zeros_like(shot)
    for e in trace.events:
        tick = F.known_at(int(e["tick"]))
        if 0 <= tick < n_ticks:
            if e["kind"] == "shoot":
                shot[tick, L.SLOT_NAMES.index(e["source"])] = True
            elif e["kind"] == "hurt":
                hurt[tick, L.SLOT_NAMES.index(e["target"])] = True
    return shot, hurt


def _empty() -> Samples:
    return Samples(
        np.zeros((0, L.PLAYER_SLOTS, F.N_RAW), np.float32),
        np.zeros((0, L.PLAYER_SLOTS, 3), np.int16),
        np.zeros((0, L.PLAYER_SLOTS), bool),
        np.zeros(0, np.int32),
    )
