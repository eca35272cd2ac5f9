"""World constants (SPEC.md §1): Counter-Strike's defaults, in Hammer units and seconds."""

TICK_RATE = 128
DT = 1.0 / TICK_RATE
DECISION_TICKS = 16  # agents decide every 125 ms

# Players: 10 slots, CT0-CT4 then T0-T4; team index 0 = offense (CT), 1 = defense (T)
PLAYER_SLOTS = 10
SLOT_NAMES = tuple([f"CT{i}" for i in range(5)] + [f"T{i}" for i in range(5)])
TEAM_NAMES = ("CT", "T")
SITE_NAMES = ("A", "B")

# Source movement (sv_* defaults)
ACCELERATE = 5.5
AIR_ACCELERATE = 12.0
AIR_WISH_CAP = 30.0  # Source caps the air wish speed, which is what makes air strafing work
FRICTION = 5.2
STOP_SPEED = 80.0
JUMP_SPEED = 301.99
GRAVITY = 800.0
STEP_HEIGHT = 18.0
WALK_FACTOR = 0.52
CROUCH_FACTOR = 0.34
DUCK_TIME = 0.125  # seconds to go fully down or up

# Player body
HALF_WIDTH = 16.0
HEIGHT_STANDING, HEIGHT_CROUCHED = 72.0, 54.0
EYE_STANDING, EYE_CROUCHED = 64.0, 46.0

# Head model (SPEC §6): the top of the torso sits below the eye, the head one neck length
# forward along the view. Standing and crouched values are interpolated by the duck amount.
TORSO_TOP_STANDING, TORSO_TOP_CROUCHED = 60.0, 42.0
NECK_LENGTH = 4.0
HEAD_RADIUS = 5.0

# Retakes rules
ROUND_TIME = 40.0
DEFUSE_TIME_KIT, DEFUSE_TIME_NO_KIT = 5.0, 10.0
DEFUSE_RANGE = 62.0
MAX_PLAYERS_PER_TEAM = 5
MAX_HEALTH = 100
