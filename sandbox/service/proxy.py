"""A websocket proxy from the service's public port to a viser server on loopback, so the page
and its embedded viewers work behind one port."""

from __future__ import annotations

import asyncio
import contextlib

import viser
import websockets
from fastapi import WebSocket, WebSocketDisconnect

SUBPROTOCOL = f"viser-v{viser.__version__}"


async def proxy_websocket(client: WebSocket, upstream_url: str, headers: dict) -> None:
    """Relay frames both ways; `headers` go upstream with the handshake (the secret)."""
    offered = client.scope.get("subprotocols", [])
    protocol = SUBPROTOCOL if SUBPROTOCOL in offered else next(iter(offered), None)
    try:
        upstream = await websockets.connect(
            upstream_url,
            additional_headers=headers,
            subprotocols=[protocol] if protocol else None,
            max_size=None,
            compression=None,
        )
    except OSError:
        await client.close(code=1011)
        return
    await client.accept(subprotocol=protocol)

    async def to_upstream() -> None:
        while True:
            message = await client.receive()
            if message["type"] == "websocket.disconnect":
                return
            data = message.get("bytes")
            await upstream.send(data if data is not None else message.get("text", ""))

    async def to_client() -> None:
        async for data in upstream:
            if isinstance(data, bytes):
                await client.send_bytes(data)
            else:
                await client.send_text(data)

    tasks = [asyncio.create_task(to_upstream()), asyncio.create_task(to_client())]
    try:
        await asyncio.wait(tasks, return_when=asyncio.FIRST_COMPLETED)
    except WebSocketDisconnect:
        pass
    finally:
        for t in tasks:
            t.cancel()
        await upstream.close()
        with contextlib.suppress(RuntimeError, WebSocketDisconnect):  # the browser closed it
            await client.close()
