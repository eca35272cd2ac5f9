"""The second-order aim controller (SPEC.md §6) and the fire rules."""

from __future__ import annotations

import math
from dataclasses import dataclass

FREQUENCY, DAMPING, RESPONSE = 1.6, 0.76, 0.5
MAX_SPEED = 15.0  # degrees per tick
MAX_ACCEL = 5.0  # degrees per tick per tick
SPRAY_MOVING, SPRAY, BURST = 60.0, 600.0, 1200.0  # distance table (units)
CROUCH_WITHIN = 100.0
CROSSHAIR_CHECK_DEG = 10.0  # a danger area counts as checked once the view is this close
BURST_SHOTS = 3
BURST_PAUSE, TAP_PAUSE = 0.35, 0.4  # seconds between bursts / single taps


def wrap(deg: float) -> float:
    return (deg + 180.0) % 360.0 - 180.0


@dataclass
class AxisState:
    y: float = 0.0  # current angle (degrees)
    v: float = 0.0  # degrees per second
    x_prev: float | None = None


class AimController:
    """Second-order dynamics y'' = (x + k3 x' - y - k1 y') / k2 on yaw and pitch, integrated
    with semi-implicit Euler at the tick rate; the per-tick change is capped at 15° and the
    change of that change at 5°. The target x is unwrapped next to y so yaw turns the short way."""

    def __init__(
        self,
        dt: float,
        f: float = FREQUENCY,
        z: float = DAMPING,
        r: float = RESPONSE,
        ticks: int = 1,
    ):
        """dt: one tick; ticks: ticks between calls (the per-call step covers all of them and
        its caps scale with them: speed × ticks, acceleration × ticks²)."""
        self.ticks = ticks
        dt = dt * ticks
        self.dt = dt
        self.max_step = MAX_SPEED * ticks
        self.max_step_change = MAX_ACCEL * ticks * ticks
        self.k1 = z / (math.pi * f)
        self.k2 = 1.0 / (2.0 * math.pi * f) ** 2
        self.k3 = r * z / (2.0 * math.pi * f)
        # a k2 below this makes the explicit step unstable at dt (standard stability bound)
        self.k2 = max(self.k2, dt * dt / 2 + dt * self.k1 / 2, dt * self.k1)
        self.yaw, self.pitch = AxisState(), AxisState()

    def reset(self, yaw: float, pitch: float) -> None:
        self.yaw, self.pitch = AxisState(yaw), AxisState(pitch)

    def step(self, yaw: float, pitch: float, target_yaw: float, target_pitch: float):
        """(yaw delta, pitch delta) per tick until the next call, toward the targets."""
        dyaw = self._axis(self.yaw, yaw, yaw + wrap(target_yaw - yaw))
        dpitch = self._axis(self.pitch, pitch, max(min(target_pitch, 89.0), -89.0))
        return dyaw, dpitch

    def _axis(self, s: AxisState, current: float, x: float) -> float:
        dt = self.dt
        if s.x_prev is None:
            s.x_prev = x
        s.x_prev = current + wrap(s.x_prev - current)  # keep the previous target near the view
        xd = (x - s.x_prev) / dt
        s.x_prev = x
        accel = (x + self.k3 * xd - current - self.k1 * s.v) / self.k2
        v_new = s.v + dt * accel
        step_prev = s.v * dt
        step = v_new * dt
        step = min(max(step, step_prev - self.max_step_change), step_prev + self.max_step_change)
        step = min(max(step, -self.max_step), self.max_step)
        s.v = step / dt
        s.y = current + step
        return step / self.ticks


@dataclass
class Trigger:
    """Fire pattern by distance: spray, bursts of three, or single taps."""

    shots_in_burst: int = 0
    pause_until: float = 0.0

    def pull(self, distance: float, now: float, fired_last_tick: bool) -> bool:
        if distance <= SPRAY:
            return True
        if now < self.pause_until:
            return False
        if fired_last_tick:
            self.shots_in_burst += 1
        limit = BURST_SHOTS if distance <= BURST else 1
        if self.shots_in_burst >= limit:
            self.shots_in_burst = 0
            self.pause_until = now + (BURST_PAUSE if distance <= BURST else TAP_PAUSE)
            return False
        return True


def crosshair_on(eye, yaw: float, pitch: float, target_feet, height: float) -> bool:
    """Does the view ray from eye hit the target's box (32 × 32 × height, feet at the bottom)?"""
    cy, sy = math.cos(math.radians(yaw)), math.sin(math.radians(yaw))
    cp, sp = math.cos(math.radians(pitch)), math.sin(math.radians(pitch))
    d = (cp * cy, cp * sy, -sp)
    lo = (target_feet[0] - 16.0, target_feet[1] - 16.0, target_feet[2])
    hi = (target_feet[0] + 16.0, target_feet[1] + 16.0, target_feet[2] + height)
    t0, t1 = 0.0, math.inf
    for k in range(3):
        if abs(d[k]) < 1e-12:
            if not lo[k] <= eye[k] <= hi[k]:
                return False
            continue
        a, b = (lo[k] - eye[k]) / d[k], (hi[k] - eye[k]) / d[k]
        t0, t1 = max(t0, min(a, b)), min(t1, max(a, b))
    return t0 <= t1
