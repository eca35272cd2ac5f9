"""Running the service (and the study page) under uvicorn: the one place that picks its settings.

Websockets go through wsproto: uvicorn's default websockets-sansio layer never answers a
handshake whose request line is over 8 KB (its parser error hits an assertion), so a 12 KB path
held the connection open; wsproto answers every malformed or refused handshake with an HTTP
status and closes.

Before serving, everything loaded so far (the libraries, the map) is frozen out of Python's
garbage collector: its full collections then scan only what the sessions make, instead of
stopping every thread for tens of ms over the whole heap (a session's ticks included).
"""

from __future__ import annotations

import contextlib
import gc
import socket
import threading
import time
from collections.abc import Iterator

import uvicorn

WEBSOCKETS = "wsproto"


def uvicorn_config(app, host: str, port: int) -> uvicorn.Config:
    return uvicorn.Config(app, host=host, port=port, log_level="warning", ws=WEBSOCKETS)


def server(app, host: str, port: int) -> uvicorn.Server:
    """A uvicorn server for the app, with the heap loaded so far frozen (see above)."""
    gc.collect()
    gc.freeze()
    return uvicorn.Server(uvicorn_config(app, host, port))


def run_service(app, host: str, port: int) -> None:
    """Run until interrupted."""
    server(app, host, port).run()


@contextlib.contextmanager
def serving(app) -> Iterator[str]:
    """The app served on a free loopback port from a thread (benchmarks and tests): yields its
    base URL and stops it afterwards."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    running = server(app, "127.0.0.1", port)
    thread = threading.Thread(target=running.run, daemon=True)
    thread.start()
    while not running.started:
        time.sleep(0.05)
    try:
        yield f"http://127.0.0.1:{port}"
    finally:
        running.should_exit = True
        thread.join(timeout=10)
