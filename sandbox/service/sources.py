"""Movement-source names as the API takes them: checked against the registry
(`sandbox.agents.SOURCES`) when a request is validated and published as an enum when the
OpenAPI schema is made, so a source added with `register_source` is accepted and documented."""

from __future__ import annotations

from typing import Annotated

from pydantic import AfterValidator, Field

from sandbox.agents import SOURCES

from .errors import SessionError


def source_names() -> list[str]:
    """The registered movement sources, in registration order."""
    return list(SOURCES)


def check_source(name: str) -> str:
    if name not in SOURCES:
        raise SessionError(
            f"unknown movement source {name!r}; allowed: {', '.join(source_names())}"
        )
    return name


def _enum(schema: dict) -> None:
    schema["enum"] = source_names()


Source = Annotated[
    str,
    AfterValidator(check_source),
    Field(json_schema_extra=_enum, description="a movement source (GET /api/sources)"),
]
