"""Websockets of the service: playing as a player, and the viewer proxied to viser."""

import time

import numpy as np
import pytest
from fastapi.testclient import TestClient
from starlette.websockets import WebSocketDisconnect

from sandbox.agents import AgentSystem
from sandbox.bench.serve import viewer_hello
from sandbox.service.app import ServiceConfig, create_app
from sandbox.service.human_input import HeldKeys, InputError, Throttle
from sandbox.service.proxy import SUBPROTOCOL
from sandbox.service.takeover import Takeover
from simulator.scenario import RetakesConfig
from simulator.sim import Simulator


@pytest.fixture()
def client(tmp_path):
    # Starlette's test client names its websocket host "testserver" whatever its base URL
    config = ServiceConfig(clips_dir=tmp_path / "clips", allowed_hosts=("testserver",))
    with TestClient(create_app(config)) as c:
        yield c


def ct0(client, sid) -> dict:
    return next(
        p for p in client.get(f"/api/sessions/{sid}").json()["players"] if p["name"] == "CT0"
    )


def test_a_human_player_moves_with_keys_and_reverts_on_disconnect(client):
    sid = client.post(
        "/api/sessions",
        json={"default_source": "idle", "auto_restart": False, "random": {"defense": 0}},
    ).json()["id"]
    start = np.array(ct0(client, sid)["position"])
    with client.websocket_connect(f"/api/sessions/{sid}/control/CT0") as ws:
        assert ct0(client, sid)["source"] == "human"
        yaw = ct0(client, sid)["yaw"]
        for seq in range(60):  # one second of W at 60 Hz
            ws.send_json({"seq": seq, "keys": ["w"], "fire": False, "dyaw": 0.0, "dpitch": 0.0})
            time.sleep(1 / 60)
        ack = ws.receive_json()
        assert "applied" in ack
        ws.send_json({"seq": 99, "keys": ["jump"]})
        reply = ws.receive_json()
        for _ in range(200):  # acks queued before the error reply
            if "error" in reply:
                break
            reply = ws.receive_json()
        assert "keys must be a list of" in reply["error"]
        moved = np.array(ct0(client, sid)["position"]) - start
        heading = np.degrees(np.arctan2(moved[1], moved[0]))
        assert np.linalg.norm(moved[:2]) > 100  # ran forward
        assert abs((heading - yaw + 180) % 360 - 180) < 20  # along its view
    deadline = time.time() + 1.5
    while ct0(client, sid)["source"] == "human" and time.time() < deadline:
        time.sleep(0.05)
    assert ct0(client, sid)["source"] == "idle"  # back to its agent within a second


@pytest.mark.parametrize(
    "edit",
    [
        ("POST", "reset", {}),
        ("PUT", "bombsite", {"bombsite": "B"}),
        ("POST", "players", {"team": "T"}),
    ],
)
def test_a_human_player_keeps_playing_through_restarts_and_edits(client, edit):
    sid = client.post(
        "/api/sessions", json={"default_source": "idle", "random": {"defense": 1}}
    ).json()["id"]
    with client.websocket_connect(f"/api/sessions/{sid}/control/CT0") as ws:
        ws.send_json({"seq": 0, "keys": ["w"]})
        ws.receive_json()
        method, path, body = edit
        assert client.request(method, f"/api/sessions/{sid}/{path}", json=body).status_code < 300
        for seq in range(1, 40):
            ws.send_json({"seq": seq, "keys": ["w"]})
            time.sleep(1 / 60)
        state = client.get(f"/api/sessions/{sid}").json()
        assert state["error"] is None and not state["paused"]
        assert ct0(client, sid)["source"] == "human"
        assert any(ws.receive_json().get("applied", -1) >= 1 for _ in range(200))


def test_control_of_unknown_sessions_or_players_is_refused(client):
    with (
        pytest.raises(WebSocketDisconnect),
        client.websocket_connect("/api/sessions/x/control/CT0") as ws,
    ):
        ws.receive_json()
    sid = client.post("/api/sessions", json={"default_source": "idle"}).json()["id"]
    with (
        pytest.raises(WebSocketDisconnect),
        client.websocket_connect(f"/api/sessions/{sid}/control/T4") as ws,
    ):
        ws.receive_json()


def test_held_keys_become_commands_and_bad_messages_are_named():
    keys = HeldKeys()
    keys.update(HeldKeys.parse({"seq": 1, "keys": ["w", "d", "shift"], "fire": True, "dyaw": 2.0}))
    keys.update(HeldKeys.parse({"seq": 2, "keys": ["w", "d", "shift"], "fire": True, "dyaw": 1.0}))
    cmd = keys.command()
    assert (cmd.forward, cmd.side, cmd.walk, cmd.fire, cmd.yaw_delta) == (1.0, 1.0, True, True, 3.0)
    assert keys.command().yaw_delta == 0.0  # the mouse turn is applied once
    for bad, why in (
        ({"keys": ["q"]}, "keys must be a list"),
        ({"dyaw": float("nan")}, "dyaw must be a number"),
        ({"speed": 3}, "unknown field"),
        ({"keys": [[1]]}, "keys must be a list"),
        ({"keys": [{}]}, "keys must be a list"),
        ({"dyaw": 10**400}, "dyaw must be a number"),
        ({"fire": "yes"}, "fire must be true or false"),
    ):
        with pytest.raises(InputError, match=why):
            HeldKeys.parse(bad)
    for text, why in (
        ("9" * 5000, "at most 4096 characters"),
        ('{"dyaw": ' + "1" * 4090 + "}", "at most"),
        ("[" * 3000, "JSON"),
        ("[" * 5000, "at most"),
        ("{nope", "JSON"),
    ):
        with pytest.raises(InputError, match=why):
            HeldKeys.decode(text)
    with pytest.raises(InputError) as error:
        HeldKeys.parse({"keys": ["x" * 10_000]})
    assert len(str(error.value)) < 200  # never echoes a large input


def test_a_flood_of_control_messages_is_coalesced_losing_nothing():
    throttle = Throttle(rate=100.0)
    handed = []
    for seq in range(1000):  # a flood: 1000 messages at once, each turning 0.1 degree
        throttle.add(HeldKeys(frozenset({"w"}), dyaw=0.1, seq=seq))
        keys = throttle.due()
        if keys is not None:
            handed.append(keys)
    time.sleep(0.011)
    handed.append(throttle.due())
    assert len(handed) == 2  # the session's lock was taken twice, not 1000 times
    assert handed[-1].seq == 999 and sum(k.dyaw for k in handed) == pytest.approx(100.0)


def test_the_ack_pump_is_woken_by_ticks_that_apply_new_input_and_sleeps_otherwise(dust2):
    """The control socket's pump waits for these wake-ups instead of polling every 2 ms."""
    sim = Simulator(dust2)
    obs = sim.reset(RetakesConfig(), seed=0)
    agents = AgentSystem(dust2, {"CT0": "human"})
    agents.reset(obs)
    takeover, woken = Takeover(lambda *_: None), []
    human = takeover.take("CT0", "rulemove", socket=True)
    human.on_applied = lambda: woken.append(human.applied_seq)
    for seq in (0, 0, 1, 1, 1, 2):  # what the socket posted before each tick
        human.post(HeldKeys(frozenset({"w"}), seq=seq))
        takeover.apply(obs, agents)
    assert woken == [0, 1, 2]
    throttle = Throttle(rate=100.0)
    assert throttle.wait_s(0.1) == 0.1  # nothing held back: only the slow check
    throttle.add(HeldKeys(seq=0))
    throttle.due()
    throttle.add(HeldKeys(seq=1))  # held back until the interval ends
    assert 0.0 < throttle.wait_s(0.1) <= 0.01


def test_websocket_fuzz_closes_cleanly_and_the_session_plays_on(client):
    sid = client.post("/api/sessions", json={"default_source": "idle"}).json()["id"]
    frames = [
        "{",
        "[]",
        "null",
        '{"keys": [[1]]}',
        '{"keys": [{}]}',
        '{"dyaw": 1e999}',
        '{"seq": "x"}',
        "9" * 5000,
        "[" * 4000,
        '{"dyaw": ' + "7" * 400 + "}",
    ]
    with client.websocket_connect(f"/api/sessions/{sid}/control/CT0") as ws:
        for frame in frames:
            ws.send_text(frame)
            reply = ws.receive_json()
            while "error" not in reply:  # acks may come first
                reply = ws.receive_json()
            assert len(reply["error"]) < 200
        ws.send_bytes(b"\x00\x01")
        with pytest.raises(WebSocketDisconnect) as closed:
            while True:
                ws.receive_json()
        assert closed.value.code == 1003
    state = client.get(f"/api/sessions/{sid}").json()
    assert state["error"] is None and not state["paused"]


def test_one_connection_plays_a_player_and_deleting_the_session_closes_it(client):
    sid = client.post("/api/sessions", json={"default_source": "idle"}).json()["id"]
    with client.websocket_connect(f"/api/sessions/{sid}/control/CT0") as ws:
        ws.send_json({"seq": 0, "keys": []})
        with (
            pytest.raises(WebSocketDisconnect) as refused,
            client.websocket_connect(f"/api/sessions/{sid}/control/CT0") as second,
        ):
            second.receive_json()
        assert refused.value.code == 4409 and "already played" in refused.value.reason
        assert client.delete(f"/api/sessions/{sid}").status_code == 204
        with pytest.raises(WebSocketDisconnect) as closed:
            while True:
                ws.receive_json()
        assert closed.value.code == 1001


def test_the_viewer_is_served_and_proxied_on_the_same_port(client):
    sid = client.post("/api/sessions", json={"default_source": "idle"}).json()["id"]
    page = client.get(f"/viewer/{sid}/")
    assert page.status_code == 200 and "<html" in page.text.lower()
    assert client.get("/viewer/nope/").status_code == 404
    with client.websocket_connect(f"/viewer/{sid}", subprotocols=[SUBPROTOCOL]) as ws:
        assert ws.accepted_subprotocol == SUBPROTOCOL
        first = ws.receive_bytes()  # viser's msgpack scene messages
        assert len(first) > 0


def test_the_viewer_server_refuses_whoever_lacks_the_session(client):
    """The session's viser server listens on loopback; without the secret only the id-checked
    proxy knows, a local process gets 403 for the page and the scene websocket alike."""
    import asyncio
    import urllib.error
    import urllib.request

    import websockets

    from sandbox.view.guarded import SECRET_HEADER

    sid = client.post("/api/sessions", json={"default_source": "idle"}).json()["id"]
    session = client.app.state.manager.get(sid)
    url = f"127.0.0.1:{session.viewer.port}"
    with pytest.raises(urllib.error.HTTPError) as page:
        urllib.request.urlopen(f"http://{url}/", timeout=5)
    assert page.value.code == 403

    async def connect(headers):
        async with websockets.connect(
            f"ws://{url}", subprotocols=[SUBPROTOCOL], additional_headers=headers
        ) as ws:
            return len(await ws.recv())

    with pytest.raises(websockets.exceptions.InvalidStatus, match="403"):
        asyncio.run(connect({}))
    with pytest.raises(websockets.exceptions.InvalidStatus, match="403"):
        asyncio.run(connect({SECRET_HEADER: "guess"}))
    assert asyncio.run(connect({SECRET_HEADER: session.viewer.secret})) > 0  # the proxy's way


def _handshake(port: int, path: str) -> bytes:
    """A websocket upgrade request for the path over a raw socket; the first bytes back."""
    import socket

    with socket.create_connection(("127.0.0.1", port), timeout=5) as s:
        s.sendall(
            (
                f"GET {path} HTTP/1.1\r\nHost: 127.0.0.1\r\nUpgrade: websocket\r\n"
                "Connection: Upgrade\r\nSec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\n"
                "Sec-WebSocket-Version: 13\r\n\r\n"
            ).encode()
        )
        return s.recv(64)  # a TimeoutError if the server holds the connection unanswered


def test_the_real_server_answers_overlong_handshakes_and_plays_on():
    """Under uvicorn (not the test client): a 12 KB or 70 KB websocket path gets an HTTP
    status at once, and a real control socket still plays."""
    import asyncio
    import json

    import websockets

    from sandbox.bench.serve import post_json, running_service

    with running_service() as (app, base):
        port = int(base.rsplit(":", 1)[1])
        for size in (12_000, 70_000):
            answer = _handshake(port, "/api/sessions/" + "a" * size + "/control/CT0")
            assert answer.startswith(b"HTTP/1.1 4"), answer
        sid = post_json(base, "/api/sessions", {"default_source": "idle"})["id"]

        async def play() -> dict:
            url = f"{base.replace('http', 'ws')}/api/sessions/{sid}/control/CT0"
            async with websockets.connect(url) as ws:
                await ws.send(json.dumps({"seq": 7, "keys": ["w"]}))
                return json.loads(await asyncio.wait_for(ws.recv(), 5))

        assert asyncio.run(play())["applied"] == 7


def test_a_session_draws_only_while_watched_or_recorded(client):
    """Drawing a frame costs the game loop CPU, so nobody watching means nothing drawn."""
    sid = client.post("/api/sessions", json={"default_source": "idle"}).json()["id"]
    session = client.app.state.manager.get(sid)
    drawn, draw = [], session.viewer.draw
    session.viewer.draw = lambda frame: (drawn.append(frame), draw(frame))

    def frames_in(seconds: float) -> int:
        before = len(drawn)
        time.sleep(seconds)
        return len(drawn) - before

    assert frames_in(0.5) == 0
    with client.websocket_connect(f"/viewer/{sid}", subprotocols=[SUBPROTOCOL]) as ws:
        ws.send_bytes(viewer_hello())  # as a browser does
        ws.receive_bytes()
        assert frames_in(0.5) >= 5  # 30 Hz
    deadline = time.time() + 5
    while session.viewer.clients and time.time() < deadline:
        time.sleep(0.05)
    assert frames_in(0.3) == 0
    assert client.post(f"/api/sessions/{sid}/recording", json={"max_seconds": 5}).status_code == 201
    assert frames_in(0.5) >= 5
    assert client.delete(f"/api/sessions/{sid}/recording").status_code == 200


def test_deleting_a_session_prints_nothing(client, capfd):
    """`mlmove bench soak --json` and friends print JSON on stdout: viser's stop notice
    must not land there."""
    sid = client.post("/api/sessions", json={"default_source": "idle"}).json()["id"]
    capfd.readouterr()
    assert client.delete(f"/api/sessions/{sid}").status_code == 204
    assert capfd.readouterr().out == ""
