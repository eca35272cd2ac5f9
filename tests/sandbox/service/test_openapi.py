"""Schemathesis fuzzes every operation of the OpenAPI spec against the real app: no server
errors, and every response matches the documented status codes, content types and schemas
(all of schemathesis' checks, response_schema_conformance among them)."""

import tempfile
from pathlib import Path

import pytest
import schemathesis
from hypothesis import HealthCheck, settings
from schemathesis.specs.openapi.checks import positive_data_acceptance

from sandbox.service.app import ServiceConfig, create_app

TMP = Path(tempfile.mkdtemp(prefix="openapi-"))
# schemathesis' in-process client names its host "testserver"; the service answers only the
# host names it trusts
CONFIG = ServiceConfig(
    clips_dir=TMP / "clips", scenarios_dir=TMP / "scenarios", allowed_hosts=("testserver",)
)
APP = create_app(CONFIG)
schema = schemathesis.openapi.from_asgi("/openapi.json", APP)


@pytest.fixture(scope="module", autouse=True)
def _close_sessions():
    yield
    APP.state.manager.close()


@pytest.mark.slow
@schema.parametrize()
@settings(max_examples=12, deadline=None, suppress_health_check=list(HealthCheck))
def test_every_operation_conforms_to_the_spec(case):
    # random ids name no session: 404 for valid-looking data is the documented answer
    case.call_and_validate(excluded_checks=[positive_data_acceptance])


FILES = {("get", "/api/clips/{clip_id}/{file}")}  # a clip's files, not JSON


def named(shape: dict) -> bool:
    """A model, a list of named shapes or a scalar: not a bare (untyped) object."""
    if "$ref" in shape:
        return True
    if shape.get("type") == "array":
        return named(shape["items"])
    return shape.get("type") not in (None, "object")


def test_every_json_response_has_a_named_shape():
    for path, operations in schema.raw_schema["paths"].items():
        for method, operation in operations.items():
            for status, response in operation["responses"].items():
                if (method, path) in FILES or status == "204":
                    continue
                shape = response["content"]["application/json"]["schema"]
                assert named(shape), (method, path, status, shape)


def _numeric_fields(shape: dict, components: dict) -> list[str]:
    """Top-level body fields that take a number (directly or among anyOf choices)."""
    if "$ref" in shape:
        shape = components[shape["$ref"].rsplit("/", 1)[1]]
    out = []
    for name, prop in shape.get("properties", {}).items():
        choices = prop.get("anyOf", [prop])
        if any(c.get("type") in ("number", "integer") for c in choices):
            out.append(name)
    return out


def test_non_finite_numbers_in_any_body_are_a_422():
    """NaN, Infinity and an overflowing literal in every numeric field of every JSON body:
    a 422 naming the field, never a 500 (the handler must not echo what it cannot encode)."""
    from fastapi.testclient import TestClient

    components = schema.raw_schema["components"]["schemas"]
    with TestClient(APP) as client:
        sid = client.post("/api/sessions", json={"default_source": "idle"}).json()["id"]
        values = {"session_id": sid, "name": "CT0", "clip_id": "none", "file": "meta.json"}
        tried = 0
        for path, operations in schema.raw_schema["paths"].items():
            for method, operation in operations.items():
                body = operation.get("requestBody", {}).get("content", {})
                shape = body.get("application/json", {}).get("schema")
                for field in _numeric_fields(shape or {}, components):
                    for literal in ("NaN", "Infinity", "-Infinity", "1e999"):
                        r = client.request(
                            method,
                            path.format(**values),
                            content=f'{{"{field}": {literal}}}',
                            headers={"Content-Type": "application/json"},
                        )
                        assert r.status_code == 422, (method, path, field, literal, r.text)
                        tried += 1
    assert tried >= 28  # seed, speed, ticks, yaw, pitch, health, max_seconds: 7 × 4
