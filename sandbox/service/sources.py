"""Movement-source names as the API takes them: checked against the registry
(`sandbox.agents.SOURCES`) when a request is validated and published as an enum when the
OpenAPI schema is made, so a source added with `register_source` is accepted and documented."""

from __future__ import annotations

from typing import Annotated

from pydantic import AfterValidator, Field

from sandbox import agents
from sandbox.agents import SOURCES, AgentError

from .errors import SessionError


def source_names() -> list[str]:
    """The registered movement sources, in registration order."""
    return list(SOURCES)


def check_source(name: str) -> str:
    """The registry's check, as the service's error (a 4xx)."""
    try:
        return agents.check_source(name)
    except AgentError as exc:
        raise SessionError(str(exc)) from None


def _enum(schema: dict) -> None:
    schema["enum"] = source_names()


Source = Annotated[
    str,
    AfterValidator(check_source),
    Field(json_schema_extra=_enum, description="a movement source (GET /api/sources)"),
]
