"""The service's JSON API with the real app (real sessions, viser servers and files)."""

import json
import time

import numpy as np
import pytest
from fastapi.testclient import TestClient

from sandbox.agents import SOURCES, register_source
from sandbox.service.app import ServiceConfig, create_app
from simulator.scenario import bundled_scenarios
from simulator.trace import Trace
from tests.simulator.helpers import open_ground

OPEN = {"default_source": "rulemove", "auto_restart": False}

LOCAL = "http://127.0.0.1"  # the service answers loopback host names only


@pytest.fixture()
def client(tmp_path):
    config = ServiceConfig(
        clips_dir=tmp_path / "clips",
        scenarios_dir=tmp_path / "scenarios",
        max_sessions=2,
        max_clips=2,
    )
    with TestClient(create_app(config), base_url=LOCAL) as c:
        yield c


def new_session(client, **body) -> dict:
    r = client.post("/api/sessions", json={**OPEN, **body})
    assert r.status_code == 201, r.text
    return r.json()


def paused(client, **body) -> str:
    sid = new_session(client, **body)["id"]
    assert client.put(f"/api/sessions/{sid}/clock", json={"paused": True}).status_code == 200
    return sid


def player(state, name) -> dict:
    return next(p for p in state["players"] if p["name"] == name)


def test_sessions_run_in_real_time_and_are_private(client):
    created = new_session(client, random={"offense": 2, "defense": 1, "bombsite": "A"})
    sid = created["id"]
    assert len(sid) >= 20 and created["viewer"] == f"/viewer/{sid}/"
    assert [p["name"] for p in created["players"]] == ["CT0", "CT1", "T0"]
    t0 = client.get(f"/api/sessions/{sid}").json()["tick"]
    time.sleep(1.0)
    tick = client.get(f"/api/sessions/{sid}").json()["tick"]
    assert 40 < tick - t0 < 200  # ~128 ticks a second (margins for a loaded CI machine)
    assert client.get("/api/sessions").json() == []  # no ids, nothing listed
    assert [s["id"] for s in client.get("/api/sessions", params={"ids": f"{sid},nope"}).json()] == [
        sid
    ]
    r = client.get("/api/sessions/not-a-session")
    assert r.status_code == 404 and "POST /api/sessions" in r.json()["detail"]
    assert client.delete(f"/api/sessions/{sid}").status_code == 204
    assert client.get(f"/api/sessions/{sid}").status_code == 404


def test_limits_and_bad_requests_are_clear_4xx(client):
    sid = new_session(client)["id"]
    new_session(client)
    r = client.post("/api/sessions", json=OPEN)
    assert r.status_code == 429 and "at most 2 sessions" in r.json()["detail"]
    r = client.put(f"/api/sessions/{sid}/players/CT0/source", json={"source": "smart"})
    assert r.status_code == 422 and "mlmove" in r.text
    r = client.put(f"/api/sessions/{sid}/clock", json={"speed": 20})
    assert r.status_code == 422
    r = client.post(f"/api/sessions/{sid}/step", json={"ticks": 3})
    assert r.status_code == 400 and "pause it first" in r.json()["detail"]
    r = client.put(f"/api/sessions/{sid}/players/T4", json={"yaw": 10})
    assert r.status_code == 400 and "unknown player 'T4'" in r.json()["detail"]
    r = client.post("/api/sessions", json={**OPEN, "scenario": "nope", "random": {}})
    assert r.status_code == 422 and "at most one of" in r.text
    headers = {"Content-Type": "application/json"}
    for method, path, body in (
        ("POST", "/api/sessions", '{"seed": NaN}'),
        ("PUT", f"/api/sessions/{sid}/clock", '{"speed": NaN}'),
        ("PUT", f"/api/sessions/{sid}/players/CT0", '{"yaw": Infinity}'),
        ("PUT", f"/api/sessions/{sid}/players/CT0", '{"health": 1e999}'),
        ("POST", f"/api/sessions/{sid}/players", '{"team": "T", "position": [NaN, 0, 0]}'),
        ("POST", f"/api/sessions/{sid}/recording", '{"max_seconds": -Infinity}'),
    ):
        r = client.request(method, path, content=body, headers=headers)
        assert r.status_code == 422, (path, body, r.status_code)  # not a 500
        assert r.json()["detail"][0]["loc"][0] == "body"
    huge = "x" * 1_000_000
    r = client.put(f"/api/sessions/{sid}/players/CT0/source", json={"source": huge})
    assert r.status_code == 422 and len(r.content) < 2000  # the input is not echoed back
    before = client.get(f"/api/sessions/{sid}").json()
    assert before["speed"] == 1.0 and len(before["players"]) == 7  # undisturbed


@pytest.fixture()
def still():
    """A movement source registered after the app was made (removed again afterwards)."""
    register_source("still", SOURCES["idle"])
    yield "still"
    del SOURCES["still"]


def test_movement_sources_come_from_the_registry(client, still):
    assert still in client.get("/api/sources").json()
    schemas = client.get("/openapi.json").json()["components"]["schemas"]
    assert still in schemas["SetSource"]["properties"]["source"]["enum"]
    state = new_session(client, default_source=still, sources={"CT1": "rulemove"})
    assert player(state, "CT0")["source"] == still and player(state, "CT1")["source"] == "rulemove"
    sid = state["id"]
    r = client.put(f"/api/sessions/{sid}/players/CT1/source", json={"source": still})
    assert r.status_code == 200 and player(r.json(), "CT1")["source"] == still
    for bad in (
        client.put(f"/api/sessions/{sid}/players/CT1/source", json={"source": "smart"}),
        client.post("/api/sessions", json={**OPEN, "sources": {"CT0": "smart"}}),
    ):
        detail = bad.json()["detail"][0]["msg"]
        assert bad.status_code == 422 and "unknown movement source 'smart'" in detail
        assert "allowed: mlmove, rulemove" in detail and still in detail


def test_clock_pause_step_and_speed(client):
    sid = paused(client)
    t0 = client.get(f"/api/sessions/{sid}").json()["tick"]
    time.sleep(0.3)
    assert client.get(f"/api/sessions/{sid}").json()["tick"] == t0  # paused
    assert client.post(f"/api/sessions/{sid}/step", json={"ticks": 5}).json()["tick"] == t0 + 5
    state = client.put(f"/api/sessions/{sid}/clock", json={"speed": 4, "paused": False}).json()
    assert state["speed"] == 4 and not state["paused"]
    # 4x speed plays 512 ticks a second; poll so a loaded machine cannot fail it by lagging.
    deadline = time.monotonic() + 5
    while client.get(f"/api/sessions/{sid}").json()["tick"] <= t0 + 150:
        assert time.monotonic() < deadline, "the clock did not run after unpausing"
        time.sleep(0.05)


def test_players_are_placed_on_the_mesh_and_edited(client, dust2):
    sid = paused(client)
    target = open_ground(dust2)
    state = client.put(
        f"/api/sessions/{sid}/players/CT0",
        json={"position": target.tolist(), "yaw": 45, "health": 30},
    ).json()
    ct0 = player(state, "CT0")
    assert np.allclose(ct0["position"][:2], target[:2]) and ct0["health"] == 30
    assert ct0["yaw"] == pytest.approx(45) and ct0["place"] == "ExtendedA"
    off = target + [5000.0, 0.0, 0.0]  # far off the map: the nearest valid point
    ct0 = player(
        client.put(f"/api/sessions/{sid}/players/CT0", json={"position": off.tolist()}).json(),
        "CT0",
    )
    assert dust2.area_at(np.array(ct0["position"]))[0] >= 0
    state = client.put(f"/api/sessions/{sid}/players/CT1/source", json={"source": "gamebot"})
    assert player(state.json(), "CT1")["source"] == "gamebot"
    state = client.put(f"/api/sessions/{sid}/bombsite", json={"bombsite": "B"}).json()
    assert state["bombsite"] == "B" and state["tick"] == 0
    n = len(state["players"])
    assert (
        len(client.post(f"/api/sessions/{sid}/players", json={"team": "T"}).json()["players"])
        == n + 1
    )
    assert len(client.delete(f"/api/sessions/{sid}/players/CT0").json()["players"]) == n


def test_scenarios_are_saved_and_downloaded(client, tmp_path):
    sid = paused(client, scenario="a_three_way_retake")
    download = client.get(f"/api/sessions/{sid}/scenario")
    assert download.status_code == 200 and "attachment" in download.headers["content-disposition"]
    scenario = download.json()
    assert {"bombsite", "players", "time_left"} <= set(scenario)
    r = client.post(f"/api/sessions/{sid}/scenario", json={"name": "mine"})
    assert r.status_code == 201
    saved = json.loads((tmp_path / "scenarios" / "mine.json").read_text())
    assert saved["players"] == scenario["players"]
    assert r.json() == {"name": "mine"}  # no path of the server's disk
    assert client.post(f"/api/sessions/{sid}/scenario", json={"name": "mine"}).status_code == 409
    assert client.post(f"/api/sessions/{sid}/scenario", json={"name": "../x"}).status_code == 422
    shipped = {"name": "a_three_way_retake", "overwrite": True}
    r = client.post(f"/api/sessions/{sid}/scenario", json=shipped)
    assert r.status_code == 409 and "shipped" in r.json()["detail"]
    assert not (tmp_path / "scenarios" / "a_three_way_retake.json").exists()
    listed = client.get("/api/scenarios").json()
    assert "a_three_way_retake" in listed["shipped"] and listed["saved"] == ["mine"]
    again = new_session(client, scenario="mine")
    assert len(again["players"]) == len(saved["players"])


def test_saved_scenarios_are_capped_and_go_to_the_data_folder(tmp_path, monkeypatch):
    monkeypatch.setenv("MLMOVE_DATA", str(tmp_path / "data"))
    assert ServiceConfig().scenarios_dir == tmp_path / "data" / "scenarios"
    config = ServiceConfig(scenarios_dir=tmp_path / "s", clips_dir=tmp_path / "c", max_scenarios=2)
    with TestClient(create_app(config), base_url=LOCAL) as client:
        sid = paused(client, scenario="a_three_way_retake")
        for name, status in (("one", 201), ("two", 201), ("three", 409), ("one", 409)):
            r = client.post(f"/api/sessions/{sid}/scenario", json={"name": name})
            assert r.status_code == status, (name, r.text)
        assert (
            "at most 2 saved scenarios"
            in client.post(f"/api/sessions/{sid}/scenario", json={"name": "three"}).json()["detail"]
        )


def test_clips_record_load_back_and_are_limited(client, tmp_path):
    sid = new_session(client)["id"]
    assert (
        client.post(f"/api/sessions/{sid}/recording", json={"max_seconds": 30}).status_code == 201
    )
    assert client.post(f"/api/sessions/{sid}/recording", json={}).status_code == 400  # already
    time.sleep(1.0)
    meta = client.delete(f"/api/sessions/{sid}/recording").json()
    assert 0.5 < meta["seconds"] < 2.0 and sid not in json.dumps(meta)  # the id opens it
    files = {f: client.get(f"/api/clips/{meta['id']}/{f}") for f in ("clip.viser", "clip.html")}
    assert all(r.status_code == 200 for r in files.values())
    assert "__VISER_EMBED_DATA__" in files["clip.html"].text
    trace = Trace.load(tmp_path / "clips" / meta["id"] / "trace.parquet")
    assert trace.n_ticks >= meta["end_tick"]
    assert [c["id"] for c in client.get(f"/api/sessions/{sid}/clips").json()] == [meta["id"]]
    assert client.get(f"/api/clips/{meta['id']}/secret.txt").status_code == 404
    r = client.get(f"/api/clips/{'x' * 8000}/meta.json")
    assert r.status_code == 404 and len(r.text) < 300  # not a 500, not an echo
    client.post(f"/api/sessions/{sid}/recording", json={"max_seconds": 0.3})
    time.sleep(0.8)  # stops itself at the size limit
    assert not client.get(f"/api/sessions/{sid}").json()["recording"]
    assert len(client.get(f"/api/sessions/{sid}/clips").json()) == 2
    r = client.post(f"/api/sessions/{sid}/recording", json={})
    assert r.status_code == 400 and "full (2 clips)" in r.json()["detail"]
    assert client.delete(f"/api/clips/{meta['id']}").status_code == 204
    assert client.get(f"/api/clips/{meta['id']}/clip.html").status_code == 404


def test_idle_sessions_give_way_to_new_ones(tmp_path):
    app = create_app(ServiceConfig(clips_dir=tmp_path / "clips", max_sessions=1))
    app.state.manager.idle_timeout = 0.5
    with TestClient(app, base_url=LOCAL) as client:
        first = new_session(client)["id"]
        assert client.post("/api/sessions", json=OPEN).status_code == 429  # still in use
        time.sleep(0.7)
        second = new_session(client)["id"]
        assert client.get(f"/api/sessions/{first}").status_code == 404
        assert client.get(f"/api/sessions/{second}").status_code == 200


def test_rejected_creates_and_deleted_sessions_leave_nothing_behind(client):
    import multiprocessing
    import os
    import threading

    off_mesh = {
        "bombsite": "A",
        "players": [{"team": "CT", "position": [99999.0, 99999.0, 0.0]}],
    }

    def resources():  # threads, open files and viewer processes
        return (
            threading.active_count(),
            len(os.listdir("/proc/self/fd")),
            len(multiprocessing.active_children()),
        )

    r = client.post("/api/sessions", json={**OPEN, "setup": off_mesh})
    assert r.status_code == 400 and "off the nav mesh" in r.json()["detail"]
    sid = new_session(client)["id"]  # a first full cycle warms every lazy pool
    client.delete(f"/api/sessions/{sid}")
    before = resources()
    for _ in range(50):
        assert client.post("/api/sessions", json={**OPEN, "setup": off_mesh}).status_code == 400
    assert resources() == before
    for _ in range(20):
        sid = new_session(client)["id"]
        assert client.delete(f"/api/sessions/{sid}").status_code == 204
    threads, fds, children = resources()
    assert threads <= before[0] and fds <= before[1] + 2, (before, (threads, fds))
    assert children == before[2] == 0


def test_only_trusted_host_names_are_answered(tmp_path):
    config = ServiceConfig(clips_dir=tmp_path / "c", scenarios_dir=tmp_path / "s")
    with TestClient(create_app(config), base_url="http://attacker.example") as client:
        assert client.get("/api/sources").status_code == 400  # a DNS-rebinding page's name
    with TestClient(create_app(config), base_url="http://localhost:8080") as client:
        assert client.get("/api/sources").status_code == 200
    wide = ServiceConfig(clips_dir=tmp_path / "c", allowed_hosts=("sandbox.lan",))
    with TestClient(create_app(wide), base_url="http://sandbox.lan") as client:
        assert client.get("/api/sources").status_code == 200


def test_clips_outlive_restarts_and_a_broken_one_is_skipped(tmp_path):
    config = ServiceConfig(clips_dir=tmp_path / "clips", scenarios_dir=tmp_path / "s")
    with TestClient(create_app(config), base_url=LOCAL) as client:
        sid = new_session(client)["id"]
        client.post(f"/api/sessions/{sid}/recording", json={"max_seconds": 0.3})
        time.sleep(0.8)
        (clip,) = client.get(f"/api/sessions/{sid}/clips").json()
    broken = tmp_path / "clips" / "broken"
    broken.mkdir()
    (broken / "meta.json").write_text('{"id": "bro')  # truncated by a crash
    stale = tmp_path / "clips" / ".half.tmp"  # a save killed half-way
    stale.mkdir()
    with TestClient(create_app(config), base_url=LOCAL) as client:  # the service restarted
        assert not stale.exists()
        listed = client.get("/api/clips", params={"ids": f"{clip['id']},broken,nope"}).json()
        assert [c["id"] for c in listed] == [clip["id"]]
        sid = new_session(client)["id"]
        r = client.post(f"/api/sessions/{sid}/recording", json={"max_seconds": 1})
        assert r.status_code == 201  # the broken clip does not stop recording


def test_random_mode_plays_the_round_the_agent_api_gives_for_the_seed(client, dust2):
    """Same start and same game randomness as Simulator.reset(RetakesConfig(...), seed)."""
    from simulator.scenario import RetakesConfig
    from simulator.sim import Simulator

    body = {"random": {"offense": 3, "defense": 2}, "seed": 11, "paused": True}
    state = new_session(client, **body)
    assert state["paused"] and state["tick"] == 0
    served = client.app.state.manager.get(state["id"]).sim
    api = Simulator(dust2)
    api.reset(RetakesConfig(offense=3, defense=2), seed=11)
    assert served.scenario == api.scenario
    assert served.games.rng.bit_generator.state == api.games.rng.bit_generator.state


def test_integer_fields_refuse_fractions(client):
    sid = new_session(client)["id"]
    r = client.put(f"/api/sessions/{sid}/players/CT0", json={"health": 1.5})
    assert r.status_code == 422 and r.json()["detail"][0]["loc"] == ["body", "health"]
    assert client.put(f"/api/sessions/{sid}/players/CT0", json={"health": 50}).status_code == 200


def test_edits_of_a_live_round_load_again_and_a_failed_one_changes_nothing(client, dust2):
    from sandbox.service.state import live_scenario
    from simulator.scenario import ScenarioError, check_on_mesh

    state = new_session(client, paused=True, random={"offense": 2, "defense": 1})
    session = client.app.state.manager.get(state["id"])
    obs = session.sim.peek()
    area = dust2.area_at(obs.position[0:1])[0]
    edge = np.r_[dust2.nav.box_max[area][:2] + 10.0, obs.position[0, 2]]  # body over the edge
    obs.position[0] = edge
    check_on_mesh(dust2, live_scenario(obs, dust2))  # loads again: no ScenarioError
    before = (session.scenario, session.random_mode)
    real_reset = session.sim.reset

    def failing_reset(start, seed=0):
        raise ScenarioError("players.0.position is off the nav mesh")

    session.sim.reset = failing_reset
    r = client.put(f"/api/sessions/{state['id']}/bombsite", json={"bombsite": "B"})
    assert r.status_code == 400 and "off the nav mesh" in r.json()["detail"]
    assert (session.scenario, session.random_mode) == before  # the round it restarts is intact
    session.sim.reset = real_reset
    assert client.post(f"/api/sessions/{state['id']}/reset", json={}).status_code == 200


def test_a_round_whose_offense_is_wiped_out_is_edited_from_its_start(client):
    """The live state with no CT alive is no round: saving it is a 400 naming why (its setup
    saves), a bombsite switch or a new player edits the setup instead of failing."""
    state = new_session(client, paused=True, random={"offense": 2, "defense": 1})
    sid, session = state["id"], client.app.state.manager.get(state["id"])
    session.sim.set_state(players={"CT0": {"alive": False}, "CT1": {"alive": False}})
    r = client.get(f"/api/sessions/{sid}/scenario", params={"what": "current"})
    assert r.status_code == 400 and "no CT is alive" in r.json()["detail"]
    r = client.post(f"/api/sessions/{sid}/scenario", json={"name": "dead", "what": "current"})
    assert r.status_code == 400 and "no CT is alive" in r.json()["detail"]
    assert len(client.get(f"/api/sessions/{sid}/scenario").json()["players"]) == 3  # the setup
    site = "B" if state["bombsite"] == "A" else "A"
    r = client.put(f"/api/sessions/{sid}/bombsite", json={"bombsite": site})
    assert r.status_code == 200, r.text
    after = r.json()
    assert after["bombsite"] == site and after["result"] is None
    assert [p["alive"] for p in after["players"]] == [True, True, True]
    r = client.post(f"/api/sessions/{sid}/players", json={"team": "T"})
    assert r.status_code == 200 and len(r.json()["players"]) == 4


def test_the_view_is_part_of_the_session_state_and_checked(client):
    sid = paused(client, random={"offense": 2, "defense": 2, "bombsite": "B"})
    state = client.get(f"/api/sessions/{sid}").json()
    assert state["view"] == {
        "selected": "CT0",
        "overlay_team": "CT",
        "place_labels": True,
        "hidden_enemies": [],
        "follow": False,
    }
    assert state["round"] == 1 and state["kills"] == []
    ct0 = player(state, "CT0")
    assert ct0["armor"] >= 0 and ct0["weapon"] and ct0["ammo"] > 0 and "intent" in ct0
    change = {"selected": "T1", "overlay_team": "T", "hidden_enemies": ["CT1"], "follow": True}
    view = client.put(f"/api/sessions/{sid}/view", json=change).json()["view"]
    assert view == {**change, "place_labels": True}
    assert (
        client.put(f"/api/sessions/{sid}/view", json={"place_labels": False}).json()["view"][
            "selected"
        ]
        == "T1"
    )  # fields left out stay
    for bad in (
        {"selected": "T9"},
        {"overlay_team": "both"},
        {"hidden_enemies": ["x"]},
        {"zoom": 2},
    ):
        r = client.put(f"/api/sessions/{sid}/view", json=bad)
        assert r.status_code == 422, bad
    assert client.get(f"/api/sessions/{sid}").json()["view"]["overlay_team"] == "T"  # unchanged


def test_kills_are_listed_with_who_and_where(client, dust2):
    here = open_ground(dust2)
    face_off = {  # in the open, 250 units apart, looking at each other
        "bombsite": "A",
        "players": [
            {"team": "CT", "position": here.tolist(), "yaw": -90.0},
            {"team": "T", "position": (here + [0.0, -250.0, 0.0]).tolist(), "yaw": 90.0},
        ],
    }
    sid = paused(client, setup=face_off)
    for _ in range(20):
        state = client.post(f"/api/sessions/{sid}/step", json={"ticks": 64}).json()
        if state["kills"]:
            break
    kill = state["kills"][0]
    victim = player(state, kill["victim"])
    assert not victim["alive"] and kill["killer"] != kill["victim"]
    assert np.linalg.norm(np.array(kill["position"]) - victim["position"]) < 1.0
    assert client.post(f"/api/sessions/{sid}/reset", json={}).json()["kills"] == []


def test_rewind_replays_or_branches_from_a_past_moment(client, dust2):
    start = {"random": {"offense": 3, "defense": 2, "bombsite": "A"}, "default_source": "mlmove"}
    sid = new_session(client, **start, paused=True)["id"]  # at tick 0

    def positions(state):
        return np.array([p["position"] for p in state["players"]])

    at = {}
    for _ in range(6):
        state = client.post(f"/api/sessions/{sid}/step", json={"ticks": 64}).json()
        at[state["tick"]] = positions(state)
    assert state["timeline"] == {"first": 0, "last": 384, "every": 64}
    # replay: back to tick 128 (a moment), then on to 384 exactly as it went
    back = client.post(f"/api/sessions/{sid}/rewind", json={"tick": 150, "reseed": False}).json()
    assert back["tick"] == 128 and back["paused"] and back["timeline"]["last"] == 128
    assert np.allclose(positions(back), at[128])
    for _ in range(4):
        state = client.post(f"/api/sessions/{sid}/step", json={"ticks": 64}).json()
    assert state["tick"] == 384 and np.allclose(positions(state), at[384])
    # branch: new dice from tick 128 give another, valid continuation
    client.post(f"/api/sessions/{sid}/rewind", json={"tick": 128})
    for _ in range(4):
        state = client.post(f"/api/sessions/{sid}/step", json={"ticks": 64}).json()
    branched = positions(state)
    assert state["tick"] == 384 and not np.allclose(branched, at[384])
    assert all(dust2.area_at(p)[0] >= 0 for p in branched)  # on the nav mesh
    # errors name what is allowed
    r = client.post(f"/api/sessions/{sid}/rewind", json={"tick": 10_000})
    assert r.status_code == 400 and "has not happened yet" in r.json()["detail"]
    assert client.post(f"/api/sessions/{sid}/rewind", json={"tick": -1}).status_code == 422


def test_edit_mode_changes_the_setup_and_start_plays_it(client, dust2, tmp_path):
    sid = new_session(client, random={"offense": 2, "defense": 1, "bombsite": "A"})["id"]
    time.sleep(0.5)  # the round runs a little
    state = client.put(f"/api/sessions/{sid}/editing", json={"editing": True}).json()
    assert state["editing"] and state["paused"] and state["tick"] == 0
    spot = (open_ground(dust2) + [0.0, -150.0, 0.0]).tolist()
    client.put(f"/api/sessions/{sid}/players/CT1", json={"position": spot, "yaw": 45.0})
    client.post(f"/api/sessions/{sid}/players", json={"team": "T"})
    state = client.put(f"/api/sessions/{sid}/time_left", json={"seconds": 25.0}).json()
    assert state["tick"] == 0 and state["paused"] and state["editing"]
    assert state["setup_time_left"] == 25.0 and state["seconds_to_explosion"] == 25.0
    setup = client.get(f"/api/sessions/{sid}/scenario").json()
    assert len(setup["players"]) == 4 and setup["time_left"] == 25.0
    ct1 = [p for p in setup["players"] if p["team"] == "CT"][1]
    assert np.linalg.norm(np.array(ct1["position"][:2]) - spot[:2]) < 1.0 and ct1["yaw"] == 45.0
    # Start plays the setup; saving writes the setup, not the clock
    state = client.put(f"/api/sessions/{sid}/clock", json={"paused": False}).json()
    assert not state["editing"] and not state["paused"]
    time.sleep(0.5)
    client.post(f"/api/sessions/{sid}/scenario", json={"name": "edited"})
    client.post(f"/api/sessions/{sid}/scenario", json={"name": "now", "what": "current"})
    saved = json.loads((tmp_path / "scenarios" / "edited.json").read_text())
    now = json.loads((tmp_path / "scenarios" / "now.json").read_text())
    assert saved["time_left"] == 25.0 and len(saved["players"]) == 4
    assert now["time_left"] < 25.0


def test_edits_outside_edit_mode_change_the_setup_too(client):
    state = new_session(client, paused=True, random={"offense": 2, "defense": 2, "bombsite": "A"})
    sid, session = state["id"], client.app.state.manager.get(state["id"])
    client.post(f"/api/sessions/{sid}/step", json={"ticks": 256})
    session.sim.set_state(players={"T0": {"alive": False}})  # a T fell
    state = client.post(f"/api/sessions/{sid}/players", json={"team": "T"}).json()
    names = [p["name"] for p in state["players"]]
    assert names == ["CT0", "CT1", "T0", "T1", "T2"]  # added, not a replacement for T0
    assert all(p["alive"] for p in state["players"]) and state["tick"] == 0
    assert state["seconds_to_explosion"] == 40.0  # the setup's full time, not the clock's


def test_the_api_docs_and_the_favicon_need_no_network(client):
    page = client.get("/docs")
    assert page.status_code == 200 and "swagger-ui" in page.text
    assert "http://" not in page.text and "https://" not in page.text  # no CDN
    for asset in ("/docs-assets/swagger-ui-bundle.js", "/docs-assets/swagger-ui.css"):
        assert client.get(asset).status_code == 200
    assert client.get("/openapi.json").json()["info"]["title"] == "MLMove sandbox"
    icon = client.get("/favicon.ico")
    assert icon.status_code == 200 and icon.headers["content-type"].startswith("image/svg+xml")


def test_zoom_about_the_pointer_is_checked(client):
    sid = paused(client)
    assert (
        client.post(
            f"/api/sessions/{sid}/zoom", json={"x": 0.5, "y": -0.2, "factor": 0.8}
        ).status_code
        == 204
    )
    for bad in ({"x": 2, "y": 0, "factor": 1}, {"x": 0, "y": 0, "factor": 0}, {"x": 0, "y": 0}):
        assert client.post(f"/api/sessions/{sid}/zoom", json=bad).status_code == 422, bad


def test_player_states_show_the_defuse_kit_and_the_current_state_keeps_it(client, tmp_path):
    scenario = json.loads(bundled_scenarios()["a_three_way_retake"].read_text())
    cts = [p for p in scenario["players"] if p["team"] == "CT"]
    cts[0]["defuse_kit"] = False  # the first CT without a kit, the others by default with one
    (tmp_path / "scenarios").mkdir(exist_ok=True)
    (tmp_path / "scenarios" / "kitless.json").write_text(json.dumps(scenario))
    sid = paused(client, scenario="kitless")
    state = client.get(f"/api/sessions/{sid}").json()
    kits = {p["name"]: p["defuse_kit"] for p in state["players"]}
    assert kits["CT0"] is False and all(kits[f"CT{k}"] for k in range(1, len(cts)))
    assert not any(v for name, v in kits.items() if name.startswith("T"))
    current = client.get(f"/api/sessions/{sid}/scenario", params={"what": "current"}).json()
    assert [p["defuse_kit"] for p in current["players"] if p["team"] == "CT"][0] is False


def test_the_map_preview_is_the_radar_framed_as_the_3d_view(client, dust2):
    import io

    from PIL import Image

    from sandbox.view.scene import CAMERA_FOV, CAMERA_HEIGHT, SCALE

    preview = client.get("/api/map").json()
    x0, y0, x1, y1 = preview["bounds"]
    nav = dust2.nav
    assert (x0, y1) == tuple(float(v) for v in nav.radar_origin)
    assert x1 - x0 == y1 - y0 == nav.radar_size * nav.radar_scale
    assert preview["view"]["centre"] == dust2.centres.mean(axis=0)[:2].tolist()
    half_height = CAMERA_HEIGHT * np.tan(CAMERA_FOV / 2) / SCALE
    assert abs(preview["view"]["height"] / 2 - half_height) < 1e-6
    picture = client.get(preview["image"])
    assert picture.headers["content-type"] == "image/jpeg"
    image = Image.open(io.BytesIO(picture.content))
    assert image.size == (1024, 1024)
    # the place names are drawn in: the picture differs from the bare radar file
    bare = Image.open(nav.radar_file).convert("RGB").resize(image.size)
    assert np.abs(np.asarray(image, int) - np.asarray(bare, int)).mean() > 2
