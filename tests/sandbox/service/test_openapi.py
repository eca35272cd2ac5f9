"""Schemathesis fuzzes every operation of the OpenAPI spec against the real app: no server
errors, and every response matches the documented status codes and schemas."""

import tempfile
from pathlib import Path

import pytest
import schemathesis
from hypothesis import HealthCheck, settings
from schemathesis.specs.openapi.checks import positive_data_acceptance

from sandbox.service.app import ServiceConfig, create_app

TMP = Path(tempfile.mkdtemp(prefix="openapi-"))
APP = create_app(ServiceConfig(clips_dir=TMP / "clips", scenarios_dir=TMP / "scenarios"))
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
