"""A small behaviour-tree library: composites, conditions, actions and blackboards.

A node's tick(ctx) returns SUCCESS, FAILURE or RUNNING; ctx is whatever the tree's owner passes
(the agents pass a per-player context holding the blackboards). Composites remember their
running child so a RUNNING action resumes on the next tick; reset() forgets that.
"""

from __future__ import annotations

import copy
import enum
from collections.abc import Callable, Iterator
from typing import Any


class Status(enum.Enum):
    SUCCESS = "success"
    FAILURE = "failure"
    RUNNING = "running"


class Blackboard(dict):
    """Named state shared by the nodes of one player (or one team)."""

    def inspect(self) -> dict[str, Any]:
        """A deep copy for viewers and tests; changing it changes nothing."""
        return copy.deepcopy(dict(self))

    def reset(self) -> None:
        self.clear()


class Node:
    name: str

    def tick(self, ctx) -> Status:
        raise NotImplementedError

    def reset(self) -> None:
        """Forget per-run state (running children)."""

    def walk(self) -> Iterator[Node]:
        yield self


class Condition(Node):
    """SUCCESS when fn(ctx) is true, else FAILURE."""

    def __init__(self, name: str, fn: Callable[[Any], bool]):
        self.name, self.fn = name, fn

    def tick(self, ctx) -> Status:
        return Status.SUCCESS if self.fn(ctx) else Status.FAILURE


class Action(Node):
    """Runs fn(ctx), which returns a Status (None counts as SUCCESS)."""

    def __init__(self, name: str, fn: Callable[[Any], Status | None]):
        self.name, self.fn = name, fn

    def tick(self, ctx) -> Status:
        status = self.fn(ctx)
        return Status.SUCCESS if status is None else status


class _Composite(Node):
    def __init__(self, name: str, *children: Node):
        if not children:
            raise ValueError(f"{type(self).__name__} {name!r} needs at least one child")
        self.name, self.children = name, list(children)
        self._running = 0

    def reset(self) -> None:
        self._running = 0
        for child in self.children:
            child.reset()

    def walk(self) -> Iterator[Node]:
        yield self
        for child in self.children:
            yield from child.walk()


class _Chain(_Composite):
    """Ticks children in order while they return `go_on`; the first other status (or `go_on`
    after the last child) is the result. A RUNNING child is resumed next tick."""

    go_on: Status

    def tick(self, ctx) -> Status:
        for i in range(self._running, len(self.children)):
            status = self.children[i].tick(ctx)
            if status is not self.go_on:
                self._running = i if status is Status.RUNNING else 0
                return status
        self._running = 0
        return self.go_on


class Sequence(_Chain):
    """Ticks children in order until one fails or runs; SUCCESS when all succeed."""

    go_on = Status.SUCCESS


class Selector(_Chain):
    """Ticks children in order until one succeeds or runs; FAILURE when all fail."""

    go_on = Status.FAILURE


class Parallel(_Composite):
    """Ticks every child each tick. SUCCESS once `need` children succeed (default: all),
    FAILURE once that can no longer happen, else RUNNING."""

    def __init__(self, name: str, *children: Node, need: int | None = None):
        super().__init__(name, *children)
        self.need = len(children) if need is None else need

    def tick(self, ctx) -> Status:
        results = [child.tick(ctx) for child in self.children]
        ok = sum(r is Status.SUCCESS for r in results)
        failed = sum(r is Status.FAILURE for r in results)
        if ok >= self.need:
            return Status.SUCCESS
        if len(self.children) - failed < self.need:
            return Status.FAILURE
        return Status.RUNNING
