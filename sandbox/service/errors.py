"""Errors a client can cause; the service answers them with a 4xx and keeps running."""


class SessionError(ValueError):
    """A request a session cannot carry out; the message says why and what is allowed."""
