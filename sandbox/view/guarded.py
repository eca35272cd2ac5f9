"""A viser server that answers only those who know its secret.

viser 1.1.1 listens on a TCP port with no authentication, no unix-socket option and no hook of
its own, so a session's server on loopback would serve the live scene to any local process
that finds the port, bypassing the session's unguessable id. Its server is built by
`websockets.asyncio.server.serve`, whose `process_request` hook sees every request before the
handshake: while the server is constructed, serve is wrapped to add a hook that refuses (403)
any request without the server's secret header, and otherwise defers to viser's own hook
(which serves its client files). The service's proxy, the only rightful client, sends it.
"""

from __future__ import annotations

import contextlib
import hmac
import http
import io
import secrets
import threading

import viser
import websockets.asyncio.server

SECRET_HEADER = "X-MLMove-Viewer-Secret"
_building = threading.Lock()  # the wrap is process-wide while one server is constructed


def guarded_server() -> tuple[viser.ViserServer, str]:
    """A viser server on a free loopback port and the secret its clients must send."""
    secret = secrets.token_urlsafe(24)
    real_serve = websockets.asyncio.server.serve

    def serve(handler, *args, process_request=None, **kwargs):
        def check(connection, request):
            given = request.headers.get(SECRET_HEADER, "")
            if not hmac.compare_digest(given, secret):
                return connection.respond(http.HTTPStatus.FORBIDDEN, "this viewer is private\n")
            return process_request(connection, request) if process_request else None

        return real_serve(handler, *args, process_request=check, **kwargs)

    with _building, contextlib.redirect_stdout(io.StringIO()):  # viser's address banner
        websockets.asyncio.server.serve = serve
        try:
            server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
        finally:
            websockets.asyncio.server.serve = real_serve
    return server, secret


def stop_quietly(server: viser.ViserServer) -> None:
    """Stop a server without viser's notice on stdout (a command's JSON goes there)."""
    with contextlib.redirect_stdout(io.StringIO()):
        server.stop()
