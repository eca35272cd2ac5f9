"""Shooting: damage and armor arithmetic, headshots, walls, spread, fire rate, recoil."""

import numpy as np
import pytest

from simulator import _layout as L
from simulator.combat import _armor_damage, head_centre, inaccuracy
from simulator.sim import Simulator
from simulator.weapons import WEAPON_TABLE
from tests.simulator.helpers import aim, make_scenario, open_ground


def duel(world, shooter_at, target_at, target_extra=None, crouch=False):
    """T0 (AK-47) at shooter_at, CT0 at target_at facing it; returns the simulator."""
    sim = Simulator(world)
    sim.reset(
        make_scenario(
            [
                {"team": "CT", "position": tuple(target_at), "yaw": -90.0, **(target_extra or {})},
                {"team": "T", "position": tuple(shooter_at), "yaw": 90.0, "crouching": crouch},
            ]
        )
    )
    return sim


def shoot_at(sim, point, ticks=1):
    eye = sim.games.pf[0, 5, :3] + [0, 0, 64.0]
    yaw, pitch = aim(eye, point)
    sim.set_state(players={"T0": {"yaw": yaw, "pitch": pitch}})
    sim.step({"T0": {"fire": True}})
    for _ in range(ticks - 1):
        sim.step()
    sim.step({"T0": {}})
    return [e for e in sim.observe().events if e.kind != "shoot"]


@pytest.fixture()
def ground(dust2):
    return open_ground(dust2)


def test_armor_arithmetic():
    assert _armor_damage(36.0, 100.0, True, False, 0.775) == pytest.approx((27.9, 4.05))
    assert _armor_damage(144.0, 100.0, False, True, 0.775) == (144.0, 0.0)  # no helmet
    assert _armor_damage(36.0, 0.0, True, False, 0.775) == (36.0, 0.0)
    health, used = _armor_damage(36.0, 2.0, True, False, 0.775)
    assert used == 2.0 and health == pytest.approx(32.0)  # armor runs out: the rest hurts


def test_body_shot_through_armor(dust2, ground):
    sim = duel(dust2, ground, ground + [0, 100, 0])
    hurt = shoot_at(sim, ground + [0, 100, 30])
    assert [e.kind for e in hurt] == ["hurt"]
    # 36 × 0.98^(84/500) × 0.775 = 27.8 → 27 health; (35.9 - 27.8) / 2 = 4 armor
    assert hurt[0].damage == 27 and not hurt[0].headshot and hurt[0].health_after == 73
    assert sim.observe().armor[0] == 96


def test_headshot_with_and_without_helmet(dust2, ground):
    for helmet, expected in ((True, 111), (False, 143)):
        sim = duel(dust2, ground, ground + [0, 100, 0], {"helmet": helmet})
        head = np.array(head_centre(sim.games.pf, 0, 0))
        events = shoot_at(sim, head)
        assert events[0].headshot and events[0].damage == expected
        assert [e.kind for e in events] == ["hurt", "elimination"]
        assert not sim.observe().alive[0]


def test_walls_stop_bullets(dust2):
    close = np.linalg.norm(dust2.eyes[:, None] - dust2.eyes[None], axis=2) < 300
    a, b = np.argwhere(close & ~dust2.pvs & ~np.eye(dust2.n_areas, dtype=bool))[0]
    sim = duel(dust2, dust2.centres[a], dust2.centres[b])
    events = shoot_at(sim, dust2.centres[b] + [0, 0, 30], ticks=64)
    assert events == []
    assert sim.observe().health[0] == 100


def test_spread_grows_with_speed_and_in_the_air(dust2, ground):
    sim = duel(dust2, ground, ground + [0, 100, 0])
    pf, pi = sim.games.pf, sim.games.pi

    def cone(speed, airborne=False, duck=0.0):
        pf[0, 5, L.VX], pf[0, 5, L.DUCK] = speed, duck
        pi[0, 5, L.ON_GROUND] = 0 if airborne else 1
        return inaccuracy(pf, pi, 0, 5, WEAPON_TABLE)

    still, slow, half, full = cone(0), cone(0.3 * 215), cone(0.6 * 215), cone(215)
    assert still == slow < half < full  # accurate up to 34% of max speed
    assert full > 20 * still  # running shots are much less accurate
    assert cone(0, airborne=True) > half
    assert cone(0, duck=1.0) < still


def test_fire_rate_magazine_and_reload(dust2, ground):
    sim = duel(dust2, ground, ground + [0, 100, 0])
    sim.set_state(players={"T0": {"pitch": -89.0}})  # into the sky
    sim.step({"T0": {"fire": True}})
    sim.run(127)
    shots = [e for e in sim.observe().events if e.kind == "shoot"]
    assert len(shots) == 10  # 600 rounds a minute
    sim.run(int(2.1 * 128))  # t = 3.1 s: 30 shots fired by 2.9 s, reload started at 3.0 s
    assert sim.observe().ammo[5] == 0
    sim.run(int(2.2 * 128))  # t = 5.3 s
    assert sim.observe().ammo[5] == 0  # a reload takes 2.5 s
    sim.run(int(0.4 * 128))  # t = 5.7 s
    assert sim.observe().ammo[5] >= 27


def test_recoil_climbs_during_a_spray_and_recovers(dust2, ground):
    sim = duel(dust2, ground, ground + [0, 100, 0])
    sim.set_state(players={"T0": {"pitch": -89.0}})
    sim.step({"T0": {"fire": True}})
    punch = []
    for _ in range(100):
        sim.step()
        punch.append(sim.games.pf[0, 5, L.PUNCH_PITCH])
    assert punch[10] < 0 and punch[60] < punch[10]  # the aim climbs (negative pitch is up)
    sim.step({"T0": {}})
    sim.run(192)
    assert abs(sim.games.pf[0, 5, L.PUNCH_PITCH]) < 0.05 * abs(punch[60])
