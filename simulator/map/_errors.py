"""The one error type the map raises for anything a caller can get wrong."""


class MapError(ValueError):
    """Bad input to a map query or a missing/corrupt map asset; the message says what and why."""
