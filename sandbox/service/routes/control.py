"""Playing as a player: the control websocket."""

from __future__ import annotations

import asyncio
import json

from fastapi import APIRouter, WebSocket, WebSocketDisconnect

from ..deps import Manager
from ..errors import SessionError
from ..human_input import InputError
from ..responses import ControlAck, ControlError
from ..takeover import Human

router = APIRouter()


@router.websocket("/api/sessions/{session_id}/control/{name}")
async def control(websocket: WebSocket, session_id: str, name: str, manager: Manager) -> None:
    """Held keys in (see human_input), a ControlAck out each time a tick applies new input,
    a ControlError for a malformed message. Closes with 4404 for an unknown session or player;
    the player goes back to its source when the socket closes."""
    try:
        s = manager.get(session_id)
        human = s.take_control(name)
    except (KeyError, SessionError) as exc:
        await websocket.close(code=4404, reason=str(exc)[:120])
        return
    await websocket.accept()
    acks = asyncio.create_task(_send_acks(websocket, human))
    try:
        while True:
            try:
                s.human_input(name, json.loads(await websocket.receive_text()))
            except (InputError, json.JSONDecodeError) as exc:
                await websocket.send_json(ControlError(error=str(exc)).model_dump())
    except (WebSocketDisconnect, RuntimeError, SessionError):
        pass
    finally:
        acks.cancel()
        human.connected = False  # the loop gives the player back to its agent


async def _send_acks(websocket: WebSocket, human: Human) -> None:
    sent = -1
    while True:
        if human.applied_seq != sent:
            sent = human.applied_seq
            await websocket.send_json(ControlAck(applied=sent, at=human.applied_at).model_dump())
        await asyncio.sleep(0.002)
