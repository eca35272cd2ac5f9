"""One player's behaviour tree: memory ∥ (engage, remember, defuse, follow orders) → act."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from simulator.api import Command, Observation
from simulator.constants import (
    DT,
    EYE_CROUCHED,
    EYE_STANDING,
    HEIGHT_CROUCHED,
    HEIGHT_STANDING,
    NECK_LENGTH,
    TORSO_TOP_CROUCHED,
    TORSO_TOP_STANDING,
)
from simulator.map import Map

from . import aim as A
from .bt import Action, Blackboard, Condition, Selector, Sequence, Status
from .coordinator import TeamCoordinator
from .movement import STAND_STILL, decode, keys_for

OWN_MEMORY = 2.5  # s
TEAM_MEMORY = 1.0  # s
DEFUSE_WITHIN = 40.0


@dataclass
class PlayerContext:
    """Everything one player's tree reads on a tick."""

    slot: int
    obs: Observation
    seen: np.ndarray
    now: float
    bb: Blackboard
    team: TeamCoordinator
    world: Map


def head_point(obs: Observation, e: int) -> np.ndarray:
    top = TORSO_TOP_CROUCHED if obs.crouching[e] else TORSO_TOP_STANDING
    yaw, pitch = math.radians(obs.yaw[e]), math.radians(obs.pitch[e])
    d = np.array(
        [math.cos(pitch) * math.cos(yaw), math.cos(pitch) * math.sin(yaw), -math.sin(pitch)]
    )
    return obs.position[e] + [0.0, 0.0, top] + NECK_LENGTH * d


def eye_point(obs: Observation, s: int) -> np.ndarray:
    return obs.position[s] + [0.0, 0.0, EYE_CROUCHED if obs.crouching[s] else EYE_STANDING]


def _enemies(ctx: PlayerContext) -> list[int]:
    return [e for e in ctx.team.enemies if ctx.obs.alive[e]]


# --- memory ---------------------------------------------------------------------------------
def remember(ctx: PlayerContext) -> Status:
    memory = ctx.bb.setdefault("memory", {})
    for e in _enemies(ctx):
        if ctx.seen[ctx.slot, e]:
            memory[e] = (ctx.obs.position[e].copy(), ctx.now)
    for e in list(memory):
        if ctx.now - memory[e][1] > OWN_MEMORY or not ctx.obs.alive[e]:
            del memory[e]
    return Status.SUCCESS


# --- targets --------------------------------------------------------------------------------
def sees_enemy(ctx: PlayerContext) -> bool:
    return any(ctx.seen[ctx.slot, e] for e in _enemies(ctx))


def target_enemy(ctx: PlayerContext) -> Status:
    visible = [e for e in _enemies(ctx) if ctx.seen[ctx.slot, e]]
    tracked = ctx.bb.get("tracked")
    if tracked not in visible:
        me = ctx.obs.position[ctx.slot]
        tracked = min(visible, key=lambda e: float(np.linalg.norm(ctx.obs.position[e] - me)))
    ctx.bb["tracked"] = tracked
    ctx.bb["target"] = ("enemy", tracked, head_point(ctx.obs, tracked))
    return Status.SUCCESS


def recalls_enemy(ctx: PlayerContext) -> bool:
    ctx.bb["tracked"] = None
    mine = ctx.bb.get("memory", {})
    if mine:
        e = max(mine, key=lambda k: mine[k][1])
        pos = mine[e][0]
        ctx.bb["target"] = ("memory", e, pos + [0.0, 0.0, TORSO_TOP_STANDING])
        return True
    area = ctx.obs.area[ctx.slot]
    for e, s in ctx.team.sightings.items():
        if s.by != ctx.slot and ctx.now - s.time <= TEAM_MEMORY and ctx.obs.alive[e]:
            seen_area = ctx.world.nearest_area(s.position + [0, 0, 1])[0]
            if area >= 0 and ctx.world.pvs[area, seen_area]:  # relevant: I can see the spot
                ctx.bb["target"] = ("teammate", e, s.position + [0.0, 0.0, TORSO_TOP_STANDING])
                return True
    return False


def should_defuse(ctx: PlayerContext) -> bool:
    obs = ctx.obs
    if obs.team[ctx.slot] != "CT":
        return False
    near = np.linalg.norm(obs.position[ctx.slot] - obs.bomb_position) <= DEFUSE_WITHIN
    if near:
        ctx.bb["target"] = ("bomb", -1, obs.bomb_position.copy())
    return bool(near)


def follow_orders(ctx: PlayerContext) -> Status:
    area = ctx.team.danger.get(ctx.slot, -1)
    if area >= 0:
        ctx.bb["target"] = ("danger", area, ctx.world.eyes[area].copy())
        return Status.SUCCESS
    move = decode(ctx.bb.get("move", STAND_STILL))
    eye = eye_point(ctx.obs, ctx.slot)
    if move.moving:
        ahead = eye + 200.0 * np.array([math.cos(move.angle), math.sin(move.angle), 0.0])
        ctx.bb["target"] = ("movement", -1, ahead)
    else:
        ctx.bb["target"] = ("view", -1, None)
    return Status.SUCCESS


# --- actions --------------------------------------------------------------------------------
def act(ctx: PlayerContext) -> Status:
    obs, s, bb = ctx.obs, ctx.slot, ctx.bb
    kind, which, point = bb["target"]
    yaw, pitch = float(obs.yaw[s]), float(obs.pitch[s])
    eye = eye_point(obs, s)
    if point is None:
        target_yaw, target_pitch = yaw, 0.0
    else:
        d = point - eye
        target_yaw = math.degrees(math.atan2(d[1], d[0]))
        target_pitch = -math.degrees(math.atan2(d[2], math.hypot(d[0], d[1])))
    dyaw, dpitch = bb["aim"].step(yaw, pitch, target_yaw, target_pitch)
    if kind == "danger" and abs(A.wrap(target_yaw - yaw)) < A.CROSSHAIR_CHECK_DEG:
        ctx.team.mark_checked(which, ctx.now)
    forward, side, walk, crouch, jump = keys_for(bb.get("move", STAND_STILL), yaw)
    fire = False
    if kind == "enemy":
        dist = float(np.linalg.norm(obs.position[which] - obs.position[s]))
        height = HEIGHT_CROUCHED if obs.crouching[which] else HEIGHT_STANDING
        on_target = A.crosshair_on(eye, yaw, pitch, obs.position[which], height)
        fired = bb.get("last_ammo", obs.ammo[s]) > obs.ammo[s]
        fire = on_target and bb["trigger"].pull(dist, ctx.now, fired)
        crouch = crouch or dist <= A.CROUCH_WITHIN
        if fire and dist > A.SPRAY_MOVING:  # stop to shoot; only point-blank sprays move
            forward = side = 0.0
            jump = False
    bb["last_ammo"] = obs.ammo[s]
    use = kind == "bomb"
    if use:
        forward = side = 0.0
        jump = False
    bb["command"] = Command(
        forward=forward,
        side=side,
        walk=walk,
        crouch=crouch,
        jump=jump,
        fire=fire,
        reload=obs.ammo[s] == 0,
        use=use,
        yaw_delta=dyaw,
        pitch_delta=dpitch,
    )
    return Status.SUCCESS


def build_tree() -> Sequence:
    return Sequence(
        "player",
        Action("memory", remember),
        Selector(
            "decide",
            Sequence(
                "engage",
                Condition("enemy visible", sees_enemy),
                Action("target enemy", target_enemy),
            ),
            Condition("remember enemy", recalls_enemy),
            Condition("defuse", should_defuse),
            Action("follow orders", follow_orders),
        ),
        Action("act", act),
    )


def new_blackboard(obs: Observation, slot: int) -> Blackboard:
    bb = Blackboard(memory={}, tracked=None, move=STAND_STILL, trigger=A.Trigger())
    bb["aim"] = A.AimController(DT)
    bb["aim"].reset(float(obs.yaw[slot]), float(obs.pitch[slot]))
    return bb
