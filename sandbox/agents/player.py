"""One player's behaviour tree: memory ∥ (engage, remember, defuse, follow orders) → act."""

from __future__ import annotations

import math
from dataclasses import dataclass

from model.movement import STAND_STILL, decode, keys_for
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

OWN_MEMORY = 2.5  # s
TEAM_MEMORY = 1.0  # s
DEFUSE_WITHIN = 40.0


@dataclass
class PlayerContext:
    """Everything one player's tree reads on a tick."""

    slot: int
    obs: Observation
    visible: list[int]  # the living enemies this player sees now, by slot
    now: float
    bb: Blackboard
    team: TeamCoordinator
    world: Map


def head_point(obs: Observation, e: int) -> tuple[float, float, float]:
    top = TORSO_TOP_CROUCHED if obs.crouching[e] else TORSO_TOP_STANDING
    yaw, pitch = math.radians(obs.yaw[e]), math.radians(obs.pitch[e])
    x, y, z = obs.position[e].tolist()
    return (
        x + NECK_LENGTH * math.cos(pitch) * math.cos(yaw),
        y + NECK_LENGTH * math.cos(pitch) * math.sin(yaw),
        z + top - NECK_LENGTH * math.sin(pitch),
    )


def eye_point(obs: Observation, s: int) -> tuple[float, float, float]:
    x, y, z = obs.position[s].tolist()
    return x, y, z + (EYE_CROUCHED if obs.crouching[s] else EYE_STANDING)


def _distance(obs: Observation, a: int, b: int) -> float:
    return math.dist(obs.position[a].tolist(), obs.position[b].tolist())


# --- memory ---------------------------------------------------------------------------------
def remember(ctx: PlayerContext) -> Status:
    memory = ctx.bb.setdefault("memory", {})
    for e in ctx.visible:
        memory[e] = (ctx.obs.position[e].copy(), ctx.now)
    for e in list(memory):
        if ctx.now - memory[e][1] > OWN_MEMORY or not ctx.obs.alive[e]:
            del memory[e]
    return Status.SUCCESS


# --- targets --------------------------------------------------------------------------------
def sees_enemy(ctx: PlayerContext) -> bool:
    return bool(ctx.visible)


def target_enemy(ctx: PlayerContext) -> Status:
    visible = ctx.visible
    tracked = ctx.bb.get("tracked")
    if tracked not in visible:
        tracked = min(visible, key=lambda e: _distance(ctx.obs, ctx.slot, e))
    ctx.bb["tracked"] = tracked
    ctx.bb["target"] = ("enemy", tracked, head_point(ctx.obs, tracked))
    return Status.SUCCESS


def recalls_enemy(ctx: PlayerContext) -> bool:
    ctx.bb["tracked"] = None
    mine = ctx.bb.get("memory", {})
    if mine:
        e = max(mine, key=lambda k: mine[k][1])
        x, y, z = mine[e][0].tolist()
        ctx.bb["target"] = ("memory", e, (x, y, z + TORSO_TOP_STANDING))
        return True
    area = ctx.obs.area[ctx.slot]
    for e, s in ctx.team.sightings.items():
        fresh = s.by != ctx.slot and ctx.now - s.time <= TEAM_MEMORY and ctx.obs.alive[e]
        if fresh and area >= 0 and ctx.world.pvs[area, s.area]:  # relevant: I see the spot
            x, y, z = s.position.tolist()
            ctx.bb["target"] = ("teammate", e, (x, y, z + TORSO_TOP_STANDING))
            return True
    return False


def should_defuse(ctx: PlayerContext) -> bool:
    obs = ctx.obs
    if obs.team[ctx.slot] != "CT":
        return False
    near = math.dist(obs.position[ctx.slot].tolist(), obs.bomb_position.tolist()) <= DEFUSE_WITHIN
    if near:
        ctx.bb["target"] = ("bomb", -1, tuple(obs.bomb_position.tolist()))
    return near


def follow_orders(ctx: PlayerContext) -> Status:
    area = ctx.team.danger.get(ctx.slot, -1)
    if area >= 0:
        ctx.bb["target"] = ("danger", area, tuple(ctx.world.eyes[area].tolist()))
        return Status.SUCCESS
    move = decode(ctx.bb.get("move", STAND_STILL))
    x, y, z = eye_point(ctx.obs, ctx.slot)
    if move.moving:
        ahead = (x + 200.0 * math.cos(move.angle), y + 200.0 * math.sin(move.angle), z)
        ctx.bb["target"] = ("movement", -1, ahead)
    else:
        ctx.bb["target"] = ("view", -1, None)
    return Status.SUCCESS


# --- actions --------------------------------------------------------------------------------
def act(ctx: PlayerContext) -> Status:
    obs, s, bb = ctx.obs, ctx.slot, ctx.bb
    kind, which, point = bb["target"]
    view_yaw, view_pitch = float(obs.yaw[s]), float(obs.pitch[s])
    # shots go along view + aim punch: aim that at the target (recoil control), so the view
    # itself is pulled down and across against the spray
    punch_pitch, punch_yaw = obs.aim_punch[s].tolist()
    yaw, pitch = view_yaw + punch_yaw, view_pitch + punch_pitch
    eye = eye_point(obs, s)
    if point is None:
        target_yaw, target_pitch = yaw, punch_pitch
    else:
        dx, dy, dz = point[0] - eye[0], point[1] - eye[1], point[2] - eye[2]
        target_yaw = math.degrees(math.atan2(dy, dx))
        target_pitch = -math.degrees(math.atan2(dz, math.hypot(dx, dy)))
    dyaw, dpitch = bb["aim"].step(
        view_yaw, view_pitch, target_yaw - punch_yaw, target_pitch - punch_pitch
    )
    if kind == "danger" and abs(A.wrap(target_yaw - yaw)) < A.CROSSHAIR_CHECK_DEG:
        ctx.team.mark_checked(which, ctx.now)
    forward, side, walk, crouch, jump = keys_for(bb.get("move", STAND_STILL), view_yaw)
    jump = jump and bb.pop("fresh_move", False)  # press on the decision tick, then release
    fire = False
    if kind == "enemy":
        dist = _distance(obs, s, which)
        height = HEIGHT_CROUCHED if obs.crouching[which] else HEIGHT_STANDING
        on_target = A.crosshair_on(eye, yaw, pitch, obs.position[which].tolist(), height)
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


def new_blackboard(obs: Observation, slot: int, ticks_per_think: int = 1) -> Blackboard:
    bb = Blackboard(memory={}, tracked=None, move=STAND_STILL, trigger=A.Trigger())
    bb["aim"] = A.AimController(DT, ticks=ticks_per_think)
    bb["aim"].reset(float(obs.yaw[slot]), float(obs.pitch[slot]))
    return bb
