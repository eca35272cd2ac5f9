"""Agents: behaviour trees with rule-based aim and fire, movement from pluggable sources."""

from .system import SOURCES, AgentError, AgentSystem, register_source

__all__ = ["SOURCES", "AgentError", "AgentSystem", "register_source"]
