"""A round's timeline: the simulator and the agents as they were every SNAP_EVERY ticks, to
rewind to and branch from (the live view's "what if"). Rewinding cuts the moments after the
chosen one: the round that then plays on is the timeline's new future."""

from __future__ import annotations

from dataclasses import dataclass

from sandbox.agents.frozen_copy import FrozenCopy
from simulator.sim import Snapshot

from .errors import SessionError

SNAP_EVERY = 64  # ticks: a moment each half second of game time (a copy costs 2-4 ms)


@dataclass(frozen=True)
class Moment:
    tick: int
    sim: Snapshot
    agents: FrozenCopy  # of the AgentSystem: each rewind thaws a new one
    kills: int  # how many kills the round had by then


class Timeline:
    def __init__(self):
        self.moments: list[Moment] = []

    def clear(self) -> None:
        self.moments = []

    def due(self, tick: int) -> bool:
        return not self.moments or tick - self.moments[-1].tick >= SNAP_EVERY

    def add(self, moment: Moment) -> None:
        self.moments.append(moment)

    @property
    def first(self) -> int:
        return self.moments[0].tick

    def at(self, tick: int) -> Moment:
        """The latest moment at or before a tick of this round."""
        if not self.moments or tick < self.first:
            raise SessionError(
                f"tick {tick} is before this round's first moment (tick {self.first})"
            )
        return next(m for m in reversed(self.moments) if m.tick <= tick)

    def cut_after(self, tick: int) -> None:
        self.moments = [m for m in self.moments if m.tick <= tick]
