"""Playing as a player: the control websocket."""

from __future__ import annotations

import asyncio
import contextlib

from fastapi import APIRouter, WebSocket, WebSocketDisconnect

from ..deps import Manager
from ..errors import SessionError
from ..human_input import HeldKeys, InputError, Throttle
from ..responses import ControlAck, ControlError
from ..session import Session
from ..takeover import ControllerBusy, Human

router = APIRouter()
UNSUPPORTED_DATA = 1003  # websocket close codes
GOING_AWAY = 1001
NOT_FOUND, BUSY = 4404, 4409
CHECK_S = 0.1  # s between checks that the session and the player are still there


@router.websocket("/api/sessions/{session_id}/control/{name}")
async def control(websocket: WebSocket, session_id: str, name: str, manager: Manager) -> None:
    """Held keys in (JSON text frames, see human_input), a ControlAck out each time a tick
    applies new input, a ControlError for a malformed message. Closes with 4404 for an unknown
    session or player, 4409 while another connection plays the player, 1003 for a binary
    frame and 1001 when the session is deleted or the player gets another source; the player
    goes back to its source when the socket closes."""
    try:
        s = manager.get(session_id)
        human = await asyncio.to_thread(s.take_control, name, True)  # waits for the lock
    except ControllerBusy as exc:
        await websocket.close(code=BUSY, reason=str(exc)[:120])
        return
    except (KeyError, SessionError) as exc:
        await websocket.close(code=NOT_FOUND, reason=str(exc)[:120])
        return
    await websocket.accept()
    throttle = Throttle()
    pump = asyncio.create_task(_pump(websocket, s, name, human, throttle))
    try:
        await _receive(websocket, human, throttle)
    except (WebSocketDisconnect, RuntimeError):
        pass
    finally:
        pump.cancel()
        human.on_applied = None
        human.connected = False  # the loop gives the player back to its agent
        # an ack sent as the page left fails in the pump: end it here, not in the log
        with contextlib.suppress(asyncio.CancelledError, WebSocketDisconnect, RuntimeError):
            await pump


async def _receive(websocket: WebSocket, human: Human, throttle: Throttle) -> None:
    while True:
        message = await websocket.receive()
        if message["type"] == "websocket.disconnect":
            return
        if message.get("text") is None:
            await websocket.close(UNSUPPORTED_DATA, "send JSON text frames, not binary")
            return
        try:
            throttle.add(HeldKeys.decode(message["text"]))
        except InputError as exc:
            await websocket.send_json(ControlError(error=str(exc)).model_dump())
            continue
        _hand_over(human, throttle)


def _hand_over(human: Human, throttle: Throttle) -> None:
    keys = throttle.due()
    if keys is not None:
        human.post(keys)


async def _pump(websocket: WebSocket, s: Session, name: str, human: Human, throttle) -> None:
    """Acks for applied input, the throttle's held-back update, and closing the socket once
    the session or the player is gone. It sleeps until a tick applies input (the tick wakes
    it), the throttle's interval ends or CHECK_S passes: polling every 2 ms cost 8% of a core
    per idle socket, time the game loop waited for."""
    loop, applied = asyncio.get_running_loop(), asyncio.Event()

    def wake() -> None:  # on the game loop's thread
        with contextlib.suppress(RuntimeError):  # the server's event loop has closed
            loop.call_soon_threadsafe(applied.set)

    human.on_applied = wake
    sent = -1
    while s.controls(name, human):
        _hand_over(human, throttle)
        if human.applied_seq != sent:
            sent = human.applied_seq
            ack = ControlAck(applied=sent, at=human.applied_at)
            await websocket.send_json(ack.model_dump())
        applied.clear()
        with contextlib.suppress(TimeoutError):
            await asyncio.wait_for(applied.wait(), throttle.wait_s(CHECK_S))
    await websocket.close(GOING_AWAY, "the session was deleted or the player given back")
