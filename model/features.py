"""Player-token features (SPEC.md §5), shared by dataset curation and live inference.

Each of the 10 tokens (CT0-4, T0-4) holds: the NeRF-style position encoding (63), alive,
team, bombsite one-hot (A, B, none), bomb time left, crosshair angle to the nearest enemy,
seconds since last shot / hurt / enemy visible (ignoring and considering field of view) /
might have been seen by an enemy, strategy, and where the bomb is from the player: the unit
direction on the ground plane and a log-scaled distance. All are pre-scaled; no z-scoring.

The bomb features are ours, not SPEC §5's: real plants lie anywhere on a site, and without
them the model could only guess where the bomb is (its CTs stalled 100-300 units from the bomb
with every T dead). Schema 2 gave the offset ÷ 2000 units; then the CTs wandered 60-250 units
around the bomb and never reached it: the direction of a small offset was a faint signal and
the movement classes are directions, so schema 3 gives the direction itself and a distance
that resolves the last few hundred units.

Schema 4 adds how many of the player's team and of the enemy team are alive (÷ 5). Dead
players are masked out of attention, so a 1-layer model could tell "every enemy is dead" only
from the absence of their keys; its CTs then closed on the bomb after the last T died at a
third of the demonstrator's speed. Schema 4's tokens are schema 3's with these two appended,
so a schema-3 checkpoint warm-starts with their weights at zero.

RAW_SCHEMA versions what datasets store (raw values per player), FEATURE_SCHEMA the tokens
expand() makes from them (what a checkpoint was trained on): a new token encoding needs no
new data.
"""

from __future__ import annotations

import numpy as np

from model.bait import BAIT_SPACING, teammate_ahead

RAW_SCHEMA = 2
FEATURE_SCHEMA = 4
BOUNDS_LO = np.array([-2257.0, -1207.0, -204.0])
BOUNDS_HI = np.array([1832.0, 3157.0, 236.0])
FREQUENCIES = 10
POSITION_WIDTH = 3 * (1 + 2 * FREQUENCIES)  # the encoding's columns, first in a token
ANGLE_SCALE = 30.0  # degrees
SINCE_SCALE = 5.0  # seconds
ROUND_TIME = 40.0
BOMB_NEAR, BOMB_FAR = 50.0, 4000.0  # units: log1p(d / NEAR) / log1p(FAR / NEAR)
SINCE_NAMES = ("shot", "hurt", "enemy_visible_no_fov", "enemy_visible_fov", "maybe_seen")
FEATURE_NAMES = (
    tuple(f"pos_{c}" for c in "xyz")
    + tuple(f"pos_{f}{k}_{c}" for k in range(FREQUENCIES) for f in ("sin", "cos") for c in "xyz")
    + ("alive", "team", "site_a", "site_b", "site_none", "bomb_time_left", "crosshair_angle")
    + tuple(f"since_{n}" for n in SINCE_NAMES)
    + ("strategy",)
    + ("bomb_direction_x", "bomb_direction_y", "bomb_distance")
)
ADDED_IN_SCHEMA_4 = ("teammates_alive", "enemies_alive")
FEATURE_NAMES += ADDED_IN_SCHEMA_4
N_FEATURES = len(FEATURE_NAMES)
IDX_ALIVE, IDX_TEAM = FEATURE_NAMES.index("alive"), FEATURE_NAMES.index("team")
IDX_BOMB_DISTANCE = FEATURE_NAMES.index("bomb_distance")
N_FEATURES_SCHEMA_3 = N_FEATURES - len(ADDED_IN_SCHEMA_4)


def encode_positions(pos: np.ndarray) -> np.ndarray:
    """(..., 3) -> (..., 63): min-max scaled to [-1, 1], then [p, sin(2^k π p), cos(2^k π p)]."""
    p = 2.0 * (pos - BOUNDS_LO) / (BOUNDS_HI - BOUNDS_LO) - 1.0
    angles = p[..., None, :] * (np.pi * 2.0 ** np.arange(FREQUENCIES))[:, None]  # (..., K, 3)
    waves = np.stack([np.sin(angles), np.cos(angles)], axis=-2)  # (..., K, 2, 3)
    return np.concatenate([p, waves.reshape(*p.shape[:-1], -1)], axis=-1)


def crosshair_angles(pos, eye_height, yaw, pitch, alive, is_t) -> np.ndarray:
    """(S, 10) angle in degrees between each player's view and the direction to its nearest
    living enemy (by distance); inf when there is none."""
    eye = pos + np.stack([np.zeros_like(eye_height), np.zeros_like(eye_height), eye_height], -1)
    d = eye[:, None, :, :] - eye[:, :, None, :]  # (S, viewer, target, 3)
    dist = np.linalg.norm(d, axis=-1)
    enemy = (is_t[:, :, None] != is_t[:, None, :]) & alive[:, None, :] & alive[:, :, None]
    dist = np.where(enemy, dist, np.inf)
    nearest = np.argmin(dist, axis=2)
    to = np.take_along_axis(d, nearest[:, :, None, None], axis=2)[:, :, 0]
    y, p = np.radians(yaw), np.radians(pitch)
    view = np.stack([np.cos(p) * np.cos(y), np.cos(p) * np.sin(y), -np.sin(p)], axis=-1)
    cos = np.sum(view * to, axis=-1) / np.maximum(np.linalg.norm(to, axis=-1), 1e-9)
    angle = np.degrees(np.arccos(np.clip(cos, -1.0, 1.0)))
    return np.where(np.isfinite(np.min(dist, axis=2)), angle, np.inf)


def known_at(event_tick: int) -> int:
    """The first tick whose state includes an event stamped event_tick: events happen in the
    step from their tick to the next, so curation and live play both date them one later."""
    return event_tick + 1


def seconds_since(flags: np.ndarray, times: np.ndarray) -> np.ndarray:
    """(S, P) bool events at sample times (S,) -> seconds since the latest event at or before
    each sample (inf before the first)."""
    idx = np.where(flags, np.arange(len(times))[:, None], -1)
    last = np.maximum.accumulate(idx, axis=0)
    ago = times[:, None] - times[np.maximum(last, 0)]
    return np.where(last >= 0, ago, np.inf)


RAW_NAMES = (
    (
        "x",
        "y",
        "z",
        "alive",
        "team",
        "site_a",
        "site_b",
        "site_none",
        "bomb_time_left",
        "crosshair_angle",
    )
    + tuple(f"since_{n}" for n in SINCE_NAMES)
    + ("strategy",)
    + tuple(f"bomb_{c}" for c in "xyz")
)
N_RAW = len(RAW_NAMES)


def raw_tokens(
    pos: np.ndarray,  # (S, 10, 3)
    alive: np.ndarray,  # (S, 10) bool
    is_t: np.ndarray,  # (S, 10) bool
    site: np.ndarray,  # (S,) 0 = A, 1 = B, 2 = none
    elapsed: np.ndarray,  # (S,) seconds since the plant
    crosshair: np.ndarray,  # (S, 10) degrees
    since: np.ndarray,  # (S, 10, 5) seconds, in SINCE_NAMES order
    strategy: np.ndarray,  # (S,) 1 push, 0 save
    bomb: np.ndarray,  # (S, 3) bomb position
) -> np.ndarray:
    """(S, 10, N_RAW) float32: the compact form datasets store; expand() makes the tokens."""
    s, n = alive.shape

    def per_sample(v):
        return np.broadcast_to(np.asarray(v, dtype=float)[:, None, None], (s, n, 1))

    parts = [
        pos,
        alive[..., None],
        is_t[..., None],
        np.eye(3)[site][:, None, :].repeat(n, axis=1),
        per_sample(1.0 - np.clip(elapsed, 0.0, ROUND_TIME) / ROUND_TIME),
        np.minimum(crosshair / ANGLE_SCALE, 1.0)[..., None],
        np.minimum(since / SINCE_SCALE, 1.0),
        per_sample(strategy),
        np.broadcast_to(np.asarray(bomb, dtype=float)[:, None, :], (s, n, 3)),
    ]
    return np.concatenate([np.asarray(p, dtype=np.float32) for p in parts], axis=-1)


def expand(raw: np.ndarray) -> np.ndarray:
    """(..., 10, N_RAW) -> (..., 10, N_FEATURES) float32 model tokens (positions NeRF-encoded,
    the bomb as direction and distance from the player, the living players of each side)."""
    pos = raw[..., :3].astype(np.float64)
    offset = raw[..., -3:] - pos
    ground = np.hypot(offset[..., 0], offset[..., 1])[..., None]
    direction = offset[..., :2] / np.maximum(ground, 1.0)
    distance = np.log1p(np.linalg.norm(offset, axis=-1) / BOMB_NEAR) / np.log1p(
        BOMB_FAR / BOMB_NEAR
    )
    parts = [encode_positions(pos), raw[..., 3:-3], direction, distance[..., None]]
    return np.concatenate(parts + list(living_counts(raw)), axis=-1).astype(np.float32)


def every_t_dead(alive):
    """(..., 10) alive (numpy or torch bool) → (...) True where every T (tokens 5-9) is dead:
    the CTs' walk to the defuse."""
    return ~alive[..., 5:].any(-1)


def living_counts(raw: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(..., 10, N_RAW) -> the living players of each token's own team and of the enemy
    team, each (..., 10, 1) ÷ 5."""
    alive, is_t = raw[..., 3] > 0.5, raw[..., 4] > 0.5
    t = np.sum(alive & is_t, axis=-1, keepdims=True)
    ct = np.sum(alive & ~is_t, axis=-1, keepdims=True)
    own, other = np.where(is_t, t, ct), np.where(is_t, ct, t)
    return own[..., None] / 5.0, other[..., None] / 5.0


MOTION_WIDTH = 3
MOTION_SCALE = 250.0 * 0.125  # units a running player covers in the 125 ms between queries


STOOD_STEPS = 40  # decisions (125 ms each): how long a player has stood is counted up to 5 s
STILL_BELOW = 2.5  # units moved in 125 ms (20 units/s): a player moving less stands still


LEAD_WIDTH = 2
STATE_FLAGS = ("walking", "crouched", "defusing")


def state_flags(walking: np.ndarray, crouched: np.ndarray, defusing: np.ndarray) -> np.ndarray:
    """(..., 10, len(STATE_FLAGS)) bool: what each player does now that the positions cannot
    show (MODEL_CARD.md, session 46). The demonstrator draws once a round whether a player
    walks near enemies; a model that read it off the displacement put 76% of its moving
    probability on the player's stature, where the teacher keeps it 98% of the time. Beside
    a teammate who defuses a CT stands half the time, and alone it walks on: without the
    flag a lone CT creeps up to the bomb."""
    return np.stack([np.asarray(f, bool) for f in (walking, crouched, defusing)], axis=-1)


def with_history(
    tokens: np.ndarray,
    before: np.ndarray | None,
    motion: bool = False,
    stood: np.ndarray | None = None,
    lead: bool = False,
    route: np.ndarray | None = None,
    flags: np.ndarray | None = None,
) -> np.ndarray:
    """A HISTORY model's input: each token followed by the same player's token 125 ms earlier
    (the current one again where there is none). Training, live play and rollouts all pair
    their tokens here. motion: then also the player's displacement over those 125 ms (x, y, z
    ÷ MOTION_SCALE, clipped to ±2): in the NeRF-encoded pair a run is a change of 0.015 in the
    scaled position, too faint a signal for the model to read whether its player is moving.
    stood: (..., 10) decisions each player has stood still in a row (stood_steps), appended
    ÷ STOOD_STEPS: how long a wait or a hold has lasted, which the pair cannot show. lead:
    then how far each player's nearest teammate ahead leads it on the bomb and what that
    teammate closed on it over the 125 ms (lead_inputs): a 1-layer model reads neither off
    the log-scaled bomb distances of two tokens (a 300-unit lead 1600 units out is 0.04).
    route: (..., 10, ROUTE_WIDTH) the way to the bomb (model.route.route_inputs, which needs
    the map), appended last. flags: (..., 10, len(STATE_FLAGS)) state_flags, after stood."""
    before = tokens if before is None else before
    parts = [tokens, before]
    if motion:
        moved = _displacement(tokens, before) / MOTION_SCALE
        parts.append(np.clip(moved, -2.0, 2.0).astype(np.float32))
    if stood is not None:
        parts.append((np.asarray(stood)[..., None] / STOOD_STEPS).astype(np.float32))
    if flags is not None:
        parts.append(np.asarray(flags, dtype=np.float32))
    if lead:
        parts.append(lead_inputs(tokens, before))
    if route is not None:
        parts.append(np.asarray(route, dtype=np.float32))
    return np.concatenate(parts, axis=-1)


def lead_inputs(tokens: np.ndarray, before: np.ndarray) -> np.ndarray:
    """(..., 10, LEAD_WIDTH) float32: the nearest teammate ahead's lead ÷ BAIT_SPACING
    (clipped to 2, and 2 where there is none) and what it closed on the bomb ÷ MOTION_SCALE
    (clipped to ±2, 0 where none), from the tokens now and 125 ms before (model.bait)."""
    pos = _positions(tokens)
    now, then = _bomb_distances(tokens), _bomb_distances(before)
    alive, is_t = tokens[..., IDX_ALIVE] > 0.5, tokens[..., IDX_TEAM] > 0.5
    ahead, closed = teammate_ahead(pos, now, then - now, alive, is_t)
    scaled = [np.minimum(ahead / BAIT_SPACING, 2.0), np.clip(closed / MOTION_SCALE, -2.0, 2.0)]
    return np.stack(scaled, axis=-1).astype(np.float32)


def _positions(tokens: np.ndarray) -> np.ndarray:
    """(..., 10, 3) world positions back from the tokens' scaled ones."""
    return (tokens[..., :3] + 1.0) / 2.0 * (BOUNDS_HI - BOUNDS_LO) + BOUNDS_LO


def _bomb_distances(tokens: np.ndarray) -> np.ndarray:
    """(..., 10) straight-line distances to the bomb back from the log-scaled feature."""
    f = tokens[..., IDX_BOMB_DISTANCE].astype(np.float64)
    return BOMB_NEAR * np.expm1(f * np.log1p(BOMB_FAR / BOMB_NEAR))


def _displacement(tokens: np.ndarray, before: np.ndarray) -> np.ndarray:
    """(..., 10, 3) world units each player moved from `before` to `tokens`."""
    return (tokens[..., :3] - before[..., :3]) * ((BOUNDS_HI - BOUNDS_LO) / 2.0)


def stood_still(tokens: np.ndarray, before: np.ndarray | None) -> np.ndarray:
    """(..., 10) bool: moved less than STILL_BELOW between the pair (False without one)."""
    if before is None:
        return np.zeros(tokens.shape[:-1], dtype=bool)
    return np.linalg.norm(_displacement(tokens, before), axis=-1) < STILL_BELOW


def stood_steps(count: np.ndarray, still: np.ndarray) -> np.ndarray:
    """The next count of decisions stood still in a row: one more where the player stood
    still (up to STOOD_STEPS), zero where it moved."""
    return np.where(still, np.minimum(count + 1, STOOD_STEPS), 0)
