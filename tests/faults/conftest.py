"""The fault suite reuses the model tests' scripted round."""

from tests.model.conftest import scripted  # noqa: F401
