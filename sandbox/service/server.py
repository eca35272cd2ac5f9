"""Running the service (and the study page) under uvicorn: the one place that picks its settings.

Websockets go through wsproto: uvicorn's default websockets-sansio layer never answers a
handshake whose request line is over 8 KB (its parser error hits an assertion), so a 12 KB path
held the connection open; wsproto answers every malformed or refused handshake with an HTTP
status and closes.
"""

from __future__ import annotations

import uvicorn

WEBSOCKETS = "wsproto"


def uvicorn_config(app, host: str, port: int) -> uvicorn.Config:
    return uvicorn.Config(app, host=host, port=port, log_level="warning", ws=WEBSOCKETS)


def run_service(app, host: str, port: int) -> None:
    """Run until interrupted."""
    uvicorn.Server(uvicorn_config(app, host, port)).run()
