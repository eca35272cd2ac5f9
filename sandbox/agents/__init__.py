"""Agents: behaviour trees with rule-based aim and fire, movement from pluggable sources."""

from .system import (
    SOURCES,
    AgentError,
    AgentSystem,
    check_source,
    playable_sources,
    register_source,
)

__all__ = [
    "SOURCES",
    "AgentError",
    "AgentSystem",
    "check_source",
    "playable_sources",
    "register_source",
]
