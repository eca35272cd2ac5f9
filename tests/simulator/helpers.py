"""Small builders shared by the simulator tests."""

from __future__ import annotations

import math

import numpy as np

from simulator.api import Command
from simulator.scenario import Scenario
from simulator.sim import Simulator

OPEN_AREA = 8782  # ExtendedA: flat floor for 300 units either way along y


def open_ground(world) -> np.ndarray:
    return world.centres[world.index_of(OPEN_AREA)[0]].copy()


def make_scenario(players: list[dict], site: str = "A", **extra) -> Scenario:
    return Scenario.model_validate({"bombsite": site, "players": players, **extra})


def solo(world, position, yaw=90.0, team="CT", **extra) -> Simulator:
    """A simulator with one CT (and one far-away T) for movement tests."""
    sim = Simulator(world)
    far_t = world.centres[world.areas_of_place("TSpawn")[0]]
    sim.reset(
        make_scenario(
            [
                {"team": team, "position": tuple(position), "yaw": yaw, **extra},
                {"team": "T", "position": tuple(far_t)},
            ]
        )
    )
    return sim


def speed(sim, slot=0) -> float:
    return float(np.hypot(*sim.observe().velocity[slot, :2]))


def hold(sim, ticks: int, **command) -> list[np.ndarray]:
    """Hold a command on CT0 for `ticks` ticks; returns CT0's feet position after each."""
    sim.step({"CT0": Command(**command)})
    out = [sim.games.pf[0, 0, :3].copy()]
    for _ in range(ticks - 1):
        sim.step()
        out.append(sim.games.pf[0, 0, :3].copy())
    return out


def edge_run(world, a_id: int, b_id: int) -> tuple[np.ndarray, float]:
    """A start point on area a 24 units from the edge it shares with b, and the yaw toward b."""
    a, b = world.index_of([a_id, b_id])
    lo_a, hi_a, lo_b, hi_b = (
        world.nav.box_min[a],
        world.nav.box_max[a],
        world.nav.box_min[b],
        world.nav.box_max[b],
    )
    mid = (np.maximum(lo_a, lo_b) + np.minimum(hi_a, hi_b)) / 2
    for axis, yaw_pos in ((0, 0.0), (1, 90.0)):
        if abs(hi_a[axis] - lo_b[axis]) < 1:
            start, yaw = mid.copy(), yaw_pos
            start[axis] = hi_a[axis] - 24
            break
        if abs(lo_a[axis] - hi_b[axis]) < 1:
            start, yaw = mid.copy(), yaw_pos + 180.0
            start[axis] = lo_a[axis] + 24
            break
    else:
        raise AssertionError(f"areas {a_id} and {b_id} do not share an edge")
    z = world.floor_z(np.r_[start, world.centres[a, 2] + 5])[0]
    return np.r_[start, z], yaw


def aim(shooter_eye: np.ndarray, target: np.ndarray) -> tuple[float, float]:
    """(yaw, pitch) from an eye point to a target point (pitch > 0 looks down)."""
    d = target - shooter_eye
    yaw = math.degrees(math.atan2(d[1], d[0]))
    pitch = -math.degrees(math.atan2(d[2], math.hypot(d[0], d[1])))
    return yaw, pitch
