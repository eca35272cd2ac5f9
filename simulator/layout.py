"""Column layout of the packed state arrays the compiled step kernel works on.

A batch of B games holds, per player slot (10 slots: CT0-CT4 then T0-T4):
  pf (B, 10, NPF) float64 and pi (B, 10, NPI) int64; per game gf (B, NGF) and gi (B, NGI).
Commands: cf (B, 10, NCF) float64 and cb (B, 10) int64 button bits.
"""

from .constants import PLAYER_SLOTS, SITE_NAMES, SLOT_NAMES, TEAM_NAMES  # noqa: F401

# pf: player floats
(
    X,
    Y,
    Z,
    VX,
    VY,
    VZ,
    YAW,
    PITCH,
    HEALTH,
    ARMOR,
    DUCK,
    PUNCH_PITCH,
    PUNCH_YAW,
    FIRE_INACC,
    NEXT_FIRE,
    RELOAD_LEFT,
    DEFUSE_LEFT,
) = range(17)
NPF = 17
# pi: player ints
(
    PRESENT,
    ALIVE,
    TEAM,
    HELMET,
    KIT,
    WEAPON,
    AMMO,
    ON_GROUND,
    WALKING,
    DEFUSING,
    AREA,
    PREV_BUTTONS,
    SPRAY,
) = range(13)
NPI = 13
# gf: game floats
(BOMB_X, BOMB_Y, BOMB_Z) = range(3)
NGF = 3
# gi: game ints
(TICK, SITE, EXPLODE_TICK, OVER, WINNER, REASON, END_TICK) = range(7)
NGI = 7
# cf: command floats
(FORWARD, SIDE, DYAW, DPITCH) = range(4)
NCF = 4
# cb: button bits
B_WALK, B_CROUCH, B_JUMP, B_FIRE, B_RELOAD, B_USE = 1, 2, 4, 8, 16, 32

# round end reasons
REASON_NONE, REASON_EXPLODED, REASON_DEFUSED, REASON_ELIMINATED = range(4)
REASON_NAMES = ("", "bomb_exploded", "bomb_defused", "offense_eliminated")

# events: rows of (kind, game, tick, source, target, damage, headshot, health_after)
EV_SHOOT, EV_HURT, EV_ELIMINATION = range(3)
EVENT_NAMES = ("shoot", "hurt", "elimination")
NEV = 8
