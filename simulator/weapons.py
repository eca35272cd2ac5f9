"""Hitscan rifles. AK-47 figures are SPEC.md §1; the others and all accuracy figures follow
CS:GO's weapon scripts (inaccuracy in radians, i.e. the scripts' values / 1000)."""

from __future__ import annotations

from dataclasses import astuple, dataclass

import numpy as np


@dataclass(frozen=True)
class Weapon:
    name: str
    max_speed: float
    rounds_per_minute: float
    magazine: int
    reload_time: float
    damage: float
    headshot_multiplier: float
    armor_penetration: float  # fraction of damage that reaches health through armor
    range_modifier: float  # damage × range_modifier^(distance / 500)
    spread: float
    inaccuracy_stand: float
    inaccuracy_crouch: float
    inaccuracy_move: float  # at full speed; ramps up from 34% of max speed
    inaccuracy_air: float
    inaccuracy_fire: float  # added per shot, recovering exponentially
    recovery_time: float
    recoil_pitch: float  # degrees of aim punch per shot at the start of a spray
    recoil_yaw: float  # amplitude of the sideways sway later in a spray


WEAPONS = {
    "ak47": Weapon(
        "ak47",
        215.0,
        600.0,
        30,
        2.5,
        36.0,
        4.0,
        0.775,
        0.98,
        0.0006,
        0.00641,
        0.00481,
        0.17506,
        0.14077,
        0.0078,
        0.427,
        1.1,
        0.8,
    ),
    "m4a4": Weapon(
        "m4a4",
        225.0,
        666.0,
        30,
        3.1,
        33.0,
        4.0,
        0.70,
        0.97,
        0.0006,
        0.0049,
        0.00368,
        0.1383,
        0.1209,
        0.007,
        0.42,
        0.95,
        0.6,
    ),
    "m4a1s": Weapon(
        "m4a1s",
        225.0,
        600.0,
        20,
        3.1,
        38.0,
        4.0,
        0.70,
        0.99,
        0.0006,
        0.0046,
        0.0033,
        0.125,
        0.1209,
        0.0065,
        0.39,
        0.85,
        0.5,
    ),
}
WEAPON_NAMES = tuple(WEAPONS)
DEFAULT_WEAPON = {"CT": "m4a4", "T": "ak47"}

# One row per weapon, in WEAPON_NAMES order, for the compiled kernels (columns: Weapon fields
# after the name).
WEAPON_TABLE = np.array([astuple(w)[1:] for w in WEAPONS.values()], dtype=np.float64)
(
    W_SPEED,
    W_RPM,
    W_MAG,
    W_RELOAD,
    W_DAMAGE,
    W_HEAD,
    W_ARMOR_PEN,
    W_RANGE,
    W_SPREAD,
    W_STAND,
    W_CROUCH,
    W_MOVE,
    W_AIR,
    W_FIRE,
    W_RECOVERY,
    W_RECOIL_P,
    W_RECOIL_Y,
) = range(17)
