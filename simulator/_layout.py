"""Column layout of the packed state arrays the compiled step kernel works on (private to the
simulator: everything outside reads Observation and Trace).

A batch of B games holds, per player slot (10 slots: CT0-CT4 then T0-T4):
  pf (B, 10, NPF) float64 and pi (B, 10, NPI) int64; per game gf (B, NGF) and gi (B, NGI).
Commands: cf (B, 10, NCF) float64 and cb (B, 10) int64 button bits.
The column names are the one list of fields: the index constants are looked up in them, and
traces store each column under its name.
"""

from .constants import PLAYER_SLOTS, SITE_NAMES, SLOT_NAMES, TEAM_NAMES  # noqa: F401

# pf: player floats
PLAYER_FLOATS = (
    "x",
    "y",
    "z",
    "vx",
    "vy",
    "vz",
    "yaw",
    "pitch",
    "health",
    "armor",
    "duck",
    "punch_pitch",
    "punch_yaw",
    "fire_inaccuracy",
    "next_fire",
    "reload_left",
    "defuse_left",
)
_f = PLAYER_FLOATS.index
X, Y, Z, VX, VY, VZ = _f("x"), _f("y"), _f("z"), _f("vx"), _f("vy"), _f("vz")
YAW, PITCH, HEALTH, ARMOR, DUCK = _f("yaw"), _f("pitch"), _f("health"), _f("armor"), _f("duck")
PUNCH_PITCH, PUNCH_YAW, FIRE_INACC = _f("punch_pitch"), _f("punch_yaw"), _f("fire_inaccuracy")
NEXT_FIRE, RELOAD_LEFT, DEFUSE_LEFT = _f("next_fire"), _f("reload_left"), _f("defuse_left")
NPF = len(PLAYER_FLOATS)

# pi: player ints
PLAYER_INTS = (
    "present",
    "alive",
    "team",
    "helmet",
    "kit",
    "weapon",
    "ammo",
    "on_ground",
    "walking",
    "defusing",
    "area",
    "prev_buttons",
    "spray",
)
_i = PLAYER_INTS.index
PRESENT, ALIVE, TEAM, HELMET, KIT = _i("present"), _i("alive"), _i("team"), _i("helmet"), _i("kit")
WEAPON, AMMO, ON_GROUND, WALKING = _i("weapon"), _i("ammo"), _i("on_ground"), _i("walking")
DEFUSING, AREA, PREV_BUTTONS, SPRAY = _i("defusing"), _i("area"), _i("prev_buttons"), _i("spray")
NPI = len(PLAYER_INTS)

# gf: game floats
(BOMB_X, BOMB_Y, BOMB_Z) = range(3)
NGF = 3
# gi: game ints
(TICK, SITE, EXPLODE_TICK, OVER, WINNER, REASON, END_TICK) = range(7)
NGI = 7

# cf: command floats
COMMAND_FLOATS = ("forward", "side", "yaw_delta", "pitch_delta")
_c = COMMAND_FLOATS.index
FORWARD, SIDE, DYAW, DPITCH = _c("forward"), _c("side"), _c("yaw_delta"), _c("pitch_delta")
NCF = len(COMMAND_FLOATS)
# cb: button bits
B_WALK, B_CROUCH, B_JUMP, B_FIRE, B_RELOAD, B_USE = 1, 2, 4, 8, 16, 32

# round end reasons
REASON_NONE, REASON_EXPLODED, REASON_DEFUSED, REASON_ELIMINATED = range(4)
REASON_NAMES = ("", "bomb_exploded", "bomb_defused", "offense_eliminated")

# events: rows of (kind, game, tick, source, target, damage, headshot, health_after)
EV_SHOOT, EV_HURT, EV_ELIMINATION = range(3)
EVENT_NAMES = ("shoot", "hurt", "elimination")
NEV = 8
