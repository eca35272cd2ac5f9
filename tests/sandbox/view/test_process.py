"""A session's viewer in its own process: what the service asks of it (frames, zoom, a
recording, the viewers' cameras), what it tells back (viewers joining and leaving), and what
happens when it fails, dies or is closed."""

import asyncio
import os
import signal
import time

import pytest
import websockets

from sandbox.agents import AgentSystem
from sandbox.bench.serve import viewer_hello
from sandbox.service.proxy import SUBPROTOCOL
from sandbox.view.guarded import SECRET_HEADER
from sandbox.view.process import ViewerError, ViewerProcess
from sandbox.view.scene import build_frame
from sandbox.view.settings import ViewSettings
from simulator.scenario import RetakesConfig
from simulator.sim import Simulator
from tests.waiting import wait_for


def a_frame(world):
    sim = Simulator(world)
    obs = sim.reset(RetakesConfig(offense=2, defense=2), seed=3)
    agents = AgentSystem(world, default_source="rulemove", seed=3)
    agents.reset(obs)
    sources = {n: "rulemove" for n, ok in zip(obs.names, obs.present, strict=True) if ok}
    return build_frame(obs, agents, sources, [], ViewSettings())


def alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    return True


@pytest.fixture
def viewer(dust2):
    viewer = ViewerProcess(dust2, on_drop=lambda *_: None, on_select=lambda _: None)
    yield viewer
    viewer.close()


def test_a_viewer_process_serves_frames_zooms_and_records(viewer, dust2):
    frame = a_frame(dust2)
    assert viewer.pid != os.getpid() and viewer.clients == 0 and viewer.cameras() == []

    async def watch() -> int:
        async with websockets.connect(
            f"ws://127.0.0.1:{viewer.port}",
            subprotocols=[SUBPROTOCOL],
            additional_headers={SECRET_HEADER: viewer.secret},
            max_size=None,
        ) as ws:
            await ws.send(viewer_hello())  # its camera: 10 units up
            await asyncio.to_thread(wait_for, lambda: viewer.clients == 1)
            (camera,) = await asyncio.to_thread(viewer.cameras)
            assert camera["position"][2] == 10.0
            viewer.zoom(0.0, 0.0, 0.5)
            lower = await asyncio.to_thread(viewer.cameras)
            assert lower[0]["position"][2] == pytest.approx(5.0)  # zoomed in: half as high
            received = 0
            viewer.draw(frame)
            with pytest.raises(TimeoutError):  # messages until the scene is sent, then quiet
                while True:
                    received += len(await asyncio.wait_for(ws.recv(), 1.0))
            return received

    assert asyncio.run(watch()) > 10_000  # the map, the players, the frame
    wait_for(lambda: viewer.clients == 0)  # it left
    recording = viewer.new_recording()
    wait_for(viewer._drawn.is_set)  # ready for the next frame
    viewer.draw(frame)
    recording.insert_sleep(0.5)
    clip = recording.serialize()
    assert len(clip) > 10_000 and viewer.error is None


def test_a_frame_is_dropped_while_the_one_before_is_being_drawn(viewer, dust2):
    frame = a_frame(dust2)
    sent = []
    real_send = viewer._send
    viewer._send = lambda *message: (sent.append(message[0]), real_send(*message))
    viewer.draw(frame)
    viewer.draw(frame)  # the first is not drawn yet
    assert sent == ["draw"]
    wait_for(viewer._drawn.is_set)
    viewer.draw(frame)
    assert sent == ["draw", "draw"]


def test_a_failure_in_the_viewer_reaches_the_session(viewer):
    viewer.draw("not a frame")  # the child's scene cannot draw it
    wait_for(lambda: viewer.error is not None)
    assert viewer.error.startswith("AttributeError")
    with pytest.raises(ViewerError, match="AttributeError"):
        viewer.zoom(0.0, 0.0, 2.0)


def test_a_question_the_viewer_cannot_answer_is_an_error_not_a_hang(viewer):
    started = time.time()
    with pytest.raises(ViewerError, match="IndexError"):  # nothing is recording
        viewer._ask("serialize")
    assert time.time() - started < 5.0 and viewer.error is None  # and the viewer lives on


def test_a_killed_viewer_is_reported_and_closing_it_still_works(dust2):
    viewer = ViewerProcess(dust2, on_drop=lambda *_: None, on_select=lambda _: None)
    os.kill(viewer.pid, signal.SIGKILL)
    wait_for(lambda: viewer.error is not None)
    assert viewer.error == "the viewer process exited"
    with pytest.raises(ViewerError, match="exited"):
        viewer.cameras()
    viewer.close()
    assert all(not t.is_alive() for t in viewer._threads)


def test_closing_a_viewer_ends_its_process_and_threads(dust2):
    viewer = ViewerProcess(dust2, on_drop=lambda *_: None, on_select=lambda _: None)
    pid = viewer.pid
    viewer.close()
    assert not alive(pid) and all(not t.is_alive() for t in viewer._threads)
