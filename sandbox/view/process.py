"""A session's viewer in a process of its own.

The viser server (its websocket threads, the scene, and the whole scene it sends a viewer who
joins: 140-220 ms of CPU) ran in the service's process and shared the GIL with every
session's ticks: in the 60-minute soak a viewer and a controller joining together delayed
ticks by 85-110 ms. Here each session's viser server and SessionScene live in a child
process, at a lower CPU priority than the ticks, fed over a pipe with the frames the session
gathers; the child tells the session what its viewers did (drags, clicks, joins, leaves).

Children are forked from a forkserver that has imported viser and the scene already, so a
viewer starts in ~0.3 s (a fresh interpreter took ~1.3 s), without forking the service's own
threads. A child exits when told to or when the service's end of the pipe closes.
"""

from __future__ import annotations

import itertools
import multiprocessing
import os
import queue
import threading
from collections.abc import Callable
from concurrent.futures import Future

import numpy as np

from simulator.map import Map

from .guarded import guarded_server, stop_quietly
from .scene import Frame, SessionScene

NICE = 10  # the viewer yields the CPU to the ticks
START_TIMEOUT = 60.0  # s for a new child to report its port
REPLY_TIMEOUT = 30.0  # s for a recording's bytes or the cameras


class ViewerError(RuntimeError):
    """The viewer process failed or is gone."""


def _context():
    ctx = multiprocessing.get_context("forkserver")
    ctx.set_forkserver_preload([__name__])  # before the forkserver's first start only
    return ctx


class ViewerProcess:
    """The service's end: draw frames, zoom, record, and callbacks for the viewers' drags
    (on_drop(name, world point)) and clicks (on_select(name)), run on a thread of its own.

    No call waits on the child: commands go out through a queue and a sender thread (a full
    pipe would otherwise block a caller holding the session's lock, and so the ticks), and a
    frame is sent only once the child has drawn the one before (else it is dropped: the next
    one, 1/30 s later, shows the whole state again)."""

    def __init__(
        self,
        world: Map,
        on_drop: Callable[[str, np.ndarray], None],
        on_select: Callable[[str], None],
        name: str = "viewer",
    ):
        ctx = _context()
        commands, child_commands = ctx.Pipe(duplex=False)[::-1]
        events, child_events = ctx.Pipe(duplex=False)
        self._process = ctx.Process(
            target=serve_viewer, args=(world, child_commands, child_events), name=name
        )
        self._process.start()
        child_commands.close()
        child_events.close()
        self._on_drop, self._on_select = on_drop, on_select
        self.clients = 0  # viewers connected now
        self.error: str | None = None
        self._closing = False
        self._drawn = threading.Event()  # the child is ready for the next frame
        self._asked = itertools.count(1)  # 0 is the start's answer
        self._answers: dict[int, Future] = {}
        self._outbox: queue.SimpleQueue = queue.SimpleQueue()
        started = self._question(0)
        self._threads = [
            threading.Thread(target=self._listen, args=(events,), name=f"{name}-events"),
            threading.Thread(target=self._deliver, args=(commands,), name=f"{name}-commands"),
        ]
        for thread in self._threads:
            thread.daemon = True
            thread.start()
        try:
            self.port, self.secret = started.result(START_TIMEOUT)
        except (ViewerError, TimeoutError) as exc:
            self.close()
            raise ViewerError(f"the viewer process did not start: {exc}") from exc
        self._drawn.set()

    @property
    def pid(self) -> int:
        return self._process.pid

    # --- commands ---------------------------------------------------------------------------
    def _send(self, *message) -> None:
        if self.error is not None:
            raise ViewerError(self.error)
        self._outbox.put(message)

    def _question(self, ask_id: int) -> Future:
        self._answers[ask_id] = answer = Future()
        return answer

    def _ask(self, kind: str, *args):
        """Send a command the child answers; its answer (ViewerError if it failed)."""
        ask_id = next(self._asked)
        answer = self._question(ask_id)
        self._send(kind, ask_id, *args)
        try:
            return answer.result(REPLY_TIMEOUT)
        except TimeoutError as exc:
            raise ViewerError(f"no answer to {kind!r} in {REPLY_TIMEOUT:.0f} s") from exc
        finally:
            self._answers.pop(ask_id, None)

    def _deliver(self, commands) -> None:
        with commands:
            while (message := self._outbox.get()) is not None:
                try:
                    commands.send(message)
                except OSError:  # the child is gone; the events thread says why
                    return

    def draw(self, frame: Frame) -> None:
        """Show a frame, unless the child is still drawing the one before (see above)."""
        if self._drawn.is_set():
            self._drawn.clear()
            self._send("draw", frame)

    def zoom(self, x: float, y: float, factor: float) -> None:
        self._send("zoom", x, y, factor)

    def cameras(self) -> list[dict]:
        """Every connected viewer's camera: position and look_at (scene units)."""
        return self._ask("cameras")

    def new_recording(self) -> RemoteRecording:
        """A scene recording in the child, from the next frame drawn (for the Recorder)."""
        self._send("record")
        return RemoteRecording(self)

    # --- events -----------------------------------------------------------------------------
    def _listen(self, events) -> None:
        try:
            while True:
                self._event(*events.recv())
        except (EOFError, OSError):
            if not self._closing and self.error is None:
                self.error = "the viewer process exited"
        finally:
            self.clients = 0
            events.close()
            for answer in list(self._answers.values()):
                if not answer.done():
                    answer.set_exception(ViewerError(self.error or "the viewer was closed"))

    def _event(self, kind: str, *args) -> None:
        if kind == "drawn":
            self._drawn.set()
        elif kind == "clients":
            self.clients = args[0]
        elif kind == "answer":
            ask_id, ok, value = args
            answer = self._answers.get(ask_id)
            if answer is not None:
                answer.set_result(value) if ok else answer.set_exception(ViewerError(value))
        elif kind == "error":
            self.error = args[0]
        elif kind == "drop":
            self._on_drop(*args)
        elif kind == "select":
            self._on_select(*args)

    def close(self) -> None:
        """Stop the child (killed if it does not stop within 5 s); its pipes and threads end."""
        self._closing = True
        self._outbox.put(("stop",))
        self._outbox.put(None)
        self._process.join(timeout=5.0)
        if self._process.is_alive():
            self._process.kill()
            self._process.join()
        self._process.close()
        for thread in self._threads:
            thread.join(timeout=5.0)


class RemoteRecording:
    """What Recorder needs of viser's scene serializer, kept in the child."""

    def __init__(self, viewer: ViewerProcess):
        self.viewer = viewer

    def insert_sleep(self, seconds: float) -> None:
        self.viewer._send("sleep", seconds)

    def serialize(self) -> bytes:
        return self.viewer._ask("serialize")


# --- the child ------------------------------------------------------------------------------
def serve_viewer(world: Map, commands, events) -> None:
    """The child's main: a guarded viser server and the scene, run by the pipe's commands."""
    os.nice(NICE)
    os.dup2(os.open(os.devnull, os.O_WRONLY), 1)  # viser's notices; the service's JSON is on 1
    send_lock, watching = threading.Lock(), set()

    def tell(*event) -> None:
        with send_lock:
            events.send(event)

    server, secret = guarded_server()
    scene = SessionScene(
        server, world, on_drop=lambda *a: tell("drop", *a), on_select=lambda n: tell("select", n)
    )

    def joined(client) -> None:
        watching.add(client.client_id)
        tell("clients", len(watching))

    def left(client) -> None:
        watching.discard(client.client_id)
        tell("clients", len(watching))

    server.on_client_connect(joined)
    server.on_client_disconnect(left)
    tell("answer", 0, True, (server.get_port(), secret))
    try:
        _run_commands(server, scene, commands, tell)
    finally:
        stop_quietly(server)


QUESTIONS = ("serialize", "cameras")  # commands that carry an id and get an answer


def _run_commands(server, scene: SessionScene, commands, tell) -> None:
    recording = []  # the scene serializer while a clip records
    while True:
        try:
            kind, *args = commands.recv()
        except (EOFError, OSError):  # the service is gone
            return
        if kind == "stop":
            return
        ask_id = args.pop(0) if kind in QUESTIONS else None
        try:
            answer = _command(server, scene, recording, kind, args)
        except Exception as exc:  # noqa: BLE001 - the session hears of it, and pauses
            error = f"{type(exc).__name__}: {exc}"
            tell(*(("answer", ask_id, False, error) if ask_id is not None else ("error", error)))
        else:
            if ask_id is not None:
                tell("answer", ask_id, True, answer)
        if kind == "draw":
            tell("drawn")


def _command(server, scene: SessionScene, recording: list, kind: str, args: list):
    if kind == "draw":
        scene.update(*args)
    elif kind == "zoom":
        scene.zoom(*args)
    elif kind == "record":
        recording[:] = [server.get_scene_serializer()]
    elif kind == "sleep":
        recording[0].insert_sleep(*args)
    elif kind == "serialize":
        return recording.pop().serialize()
    elif kind == "cameras":
        return [_camera(c.camera) for c in server.get_clients().values()]
    return None


def _camera(camera) -> dict:
    return {"position": np.asarray(camera.position), "look_at": np.asarray(camera.look_at)}
