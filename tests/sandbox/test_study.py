"""The user study end to end on short clips: creation and its blinding, the participants'
server (real, on loopback), the records, export, and the human arm."""

import base64
import csv
import dataclasses
import json
import re
import shutil
import time
import urllib.error
import urllib.request

import msgspec
import numpy as np
import pytest
import zstandard
from fastapi.testclient import TestClient
from typer.testing import CliRunner

from sandbox.cli import app
from sandbox.cli.study import study_app
from sandbox.service.app import ServiceConfig, create_app
from sandbox.service.server import serving
from sandbox.study import ResponseStore, Study
from sandbox.study.app import create_study_app
from sandbox.study.create import provenance, same_start
from sandbox.study.record import checkpoints
from sandbox.view.offline import play_round
from simulator.scenario import bundled_scenarios, parse_scenario

SCENARIOS = ("a_three_way_retake", "b_two_vs_one_late")
AGENTS = ("rulemove", "gamebot", "human-trace")
SECONDS = 2.0


def _human_trace(world, name: str):
    """A stand-in for an imported human round: the demonstrator's, thinned to 16 Hz."""
    trace = play_round(
        world, parse_scenario(bundled_scenarios()[name]), "demonstrator", max_seconds=SECONDS + 1
    )
    return dataclasses.replace(
        trace,
        meta={**trace.meta, "tick_rate": 16},
        pf=trace.pf[::8],
        pi=trace.pi[::8],
        cf=trace.cf[::8],
        cb=trace.cb[::8],
        events=[{**e, "tick": e["tick"] // 8} for e in trace.events],
    )


@pytest.fixture(scope="module")
def study_dir(tmp_path_factory, dust2):
    root = tmp_path_factory.mktemp("study")
    for k, name in enumerate(SCENARIOS):  # any names, any depth: matched by start state
        _human_trace(dust2, name).save(root / "humans" / f"round{k}" / "trace.parquet")
    args = ["create", "--scenarios", ",".join(SCENARIOS), "--agents", ",".join(AGENTS)]
    args += ["--out", str(root / "s"), "--max-seconds", "6", "--window", str(SECONDS)]
    args += ["--human-traces", str(root / "humans"), "--attention-checks", "1"]
    result = CliRunner().invoke(study_app, args)
    assert result.exit_code == 0, result.output
    return root / "s"


@pytest.fixture
def fresh(study_dir, tmp_path):
    """A copy of the study with no responses yet."""
    return shutil.copytree(study_dir, tmp_path / "s")


def test_create_writes_unlabeled_clips_and_a_record(study_dir):
    doc = json.loads((study_dir / "study.json").read_text())
    assert sorted(s["name"] for s in doc["scenarios"]) == sorted(SCENARIOS)
    ids = [c for s in doc["scenarios"] for c in s["clips"]]
    assert sorted(doc["configs"]) == sorted(ids) and len(set(ids)) == 7
    broken = [s for s in doc["scenarios"] if s["attention_clip"]]
    assert len(broken) == 1 and doc["configs"][broken[0]["attention_clip"]] == "attention-check"
    for s in doc["scenarios"]:  # one clip per configuration and scenario
        configs = sorted(doc["configs"][c] for c in s["clips"] if c != s["attention_clip"])
        assert configs == sorted(AGENTS) and s["window_seconds"] == SECONDS
        assert s["scenario"] == parse_scenario(bundled_scenarios()[s["name"]]).model_dump(
            mode="json"
        )
        assert s["human_trace"]["file"].endswith("/trace.parquet")
        assert re.fullmatch(r"[0-9a-f]{64}", s["human_trace"]["sha256"])
    names = sorted(p.name for p in (study_dir / "clips").iterdir())
    assert names == sorted(f"{i}.html" for i in ids)
    assert all(re.fullmatch(r"[0-9a-f]{16}", i) for i in ids)
    settings = doc["settings"]
    assert settings["command"].startswith(f"mlmove create --scenarios {','.join(SCENARIOS)}")
    assert "--window 2.0" in settings["command"] and "--seed 0" in settings["command"]
    assert settings["window"] == SECONDS and settings["attention_checks"] == 1
    assert re.fullmatch(r"[0-9a-f]{64}", settings["code"]["sources_sha256"])
    assert settings["environment"]["torch"] and doc["texts"]["consent"]
    assert not list(study_dir.parent.glob(".*partial*"))  # the temporary folder was renamed


def test_checkpoints_are_recorded_by_hash():
    (record,) = checkpoints(["mlmove", "rulemove"]).values()
    assert record["checkpoint"] == "model/checkpoints/default.pt"
    assert re.fullmatch(r"[0-9a-f]{64}", record["sha256"])


def test_create_errors_name_the_problem(tmp_path):
    runner = CliRunner()
    base = ["create", "--scenarios", SCENARIOS[0], "--out", str(tmp_path / "s")]
    result = runner.invoke(study_app, [*base, "--agents", "rulemove,robot"])
    assert result.exit_code == 2
    assert "unknown agent(s) ['robot']" in result.stderr and "gamebot" in result.stderr
    result = runner.invoke(study_app, [*base, "--agents", "rulemove,human-trace"])
    assert result.exit_code == 2 and "needs --human-traces" in result.stderr
    (tmp_path / "empty").mkdir()
    args = [*base, "--agents", "rulemove,human-trace", "--human-traces", str(tmp_path / "empty")]
    result = runner.invoke(study_app, args)
    assert result.exit_code == 2
    assert f"no human trace starts from scenario '{SCENARIOS[0]}'" in result.stderr
    for window, words in (("soon", "--window must be"), ("0.2", "--window must be")):
        result = runner.invoke(
            study_app, [*base, "--agents", "rulemove,gamebot", "--window", window]
        )
        assert result.exit_code == 2 and words in result.stderr
    args = [*base, "--agents", "rulemove,gamebot", "--window", "5", "--max-seconds", "3"]
    result = runner.invoke(study_app, args)
    assert result.exit_code == 2 and "end before the 5 s window" in result.stderr
    result = runner.invoke(
        study_app, [*base, "--agents", "rulemove,gamebot", "--attention-checks", "2"]
    )
    assert result.exit_code == 2 and "--attention-checks must be 0 to 1" in result.stderr
    result = runner.invoke(
        study_app, ["create", "--scenarios", "nowhere", "--agents", "rulemove,gamebot"]
    )
    assert result.exit_code == 2
    assert not (tmp_path / "s").exists()


def test_human_traces_match_by_start_state(dust2, tmp_path):
    scenario = parse_scenario(bundled_scenarios()[SCENARIOS[0]])
    trace = play_round(dust2, scenario, "rulemove", max_seconds=0.5)
    assert same_start(trace, scenario)
    other = parse_scenario(bundled_scenarios()[SCENARIOS[1]])
    assert not same_start(trace, other)
    x, y, z = scenario.players[0].position
    shifted = scenario.players[0].model_copy(update={"position": (x + 200.0, y, z)})
    moved = scenario.model_copy(update={"players": [shifted, *scenario.players[1:]]})
    assert not same_start(trace, moved)
    fewer = scenario.model_copy(update={"players": scenario.players[1:]})
    assert not same_start(trace, fewer)
    # a recorded round's start, as a scenario, matches it (the demo route of the human arm)
    trace.save(tmp_path / "round.parquet")
    args = [
        "scenarios",
        "from-trace",
        str(tmp_path / "round.parquet"),
        "--out",
        str(tmp_path / "s.json"),
    ]
    result = CliRunner().invoke(app, args)
    assert result.exit_code == 0, result.output
    assert same_start(trace, parse_scenario(tmp_path / "s.json"))
    # a clip saved in the sandbox: its meta.json says who played which slot
    trace.save(tmp_path / "clip" / "trace.parquet")
    sources = {"CT0": "human", "CT1": "mlmove", "T0": "human"}
    (tmp_path / "clip" / "meta.json").write_text(json.dumps({"sources": sources}))
    record = provenance(tmp_path / "clip" / "trace.parquet", tmp_path, trace)
    assert record["origin"] == "sandbox clip" and record["human_slots"] == ["CT0", "T0"]


def test_a_round_played_in_the_sandbox_becomes_the_human_arm(tmp_path):
    """The documented way to collect a human clip: a person takes a player of a session on the
    scenario, the round is recorded from its setup, and `study create` finds the clip in the
    clip store by its start state and records who played."""
    config = ServiceConfig(clips_dir=tmp_path / "clips", allowed_hosts=("testserver",))
    with TestClient(create_app(config)) as client:
        body = {"scenario": SCENARIOS[0], "default_source": "rulemove", "auto_restart": False}
        sid = client.post("/api/sessions", json=body).json()["id"]
        assert client.put(f"/api/sessions/{sid}/editing", json={"editing": True}).status_code == 200
        with client.websocket_connect(f"/api/sessions/{sid}/control/CT0") as ws:
            assert (
                client.post(f"/api/sessions/{sid}/recording", json={"max_seconds": 30}).status_code
                == 201
            )
            client.put(f"/api/sessions/{sid}/editing", json={"editing": False})  # Start
            for seq in range(150):  # 2.5 s of W
                ws.send_json({"seq": seq, "keys": ["w"], "fire": False, "dyaw": 0.0, "dpitch": 0.0})
                time.sleep(1 / 60)
            meta = client.delete(f"/api/sessions/{sid}/recording").json()
    assert meta["sources"]["CT0"] == "human"
    args = ["create", "--scenarios", SCENARIOS[0], "--agents", "rulemove,human-trace"]
    args += [
        "--out",
        str(tmp_path / "s"),
        "--window",
        "1.5",
        "--human-traces",
        str(tmp_path / "clips"),
    ]
    result = CliRunner().invoke(study_app, args)
    assert result.exit_code == 0, result.output
    (scenario,) = json.loads((tmp_path / "s" / "study.json").read_text())["scenarios"]
    human = scenario["human_trace"]
    assert human["file"] == f"{meta['id']}/trace.parquet" and human["human_slots"] == ["CT0"]


def _decoded(page: bytes) -> dict:
    """The viser recording embedded in a clip page."""
    raw = base64.b64decode(re.search(rb'__VISER_EMBED_DATA__ = "([^"]*)"', page).group(1))
    size = int.from_bytes(raw[:8], "little")
    inner = zstandard.ZstdDecompressor().decompress(raw[8:], max_output_size=size)
    length = int.from_bytes(inner[:8], "little")
    return msgspec.msgpack.decode(inner[8 : 8 + length])


def _get(url: str, body=None, method=None):
    data = None if body is None else json.dumps(body).encode()
    request = urllib.request.Request(url, data, {"Content-Type": "application/json"}, method=method)
    try:
        with urllib.request.urlopen(request, timeout=30) as r:
            return r.status, dict(r.headers), r.read()
    except urllib.error.HTTPError as e:
        return e.code, dict(e.headers), e.read()


def test_a_participant_cannot_tell_configurations_apart(fresh):
    """Everything a participant's browser receives for the clips of a scenario is the same
    but the motion: sizes, headers, the page around the recording, its length, its camera and
    its first frame."""
    study = Study.load(fresh)
    (token,) = ResponseStore(fresh / "responses.sqlite").invite(1)
    with serving(create_study_app(fresh)) as base:
        _get(f"{base}/api/consent", {"token": token, "agree": True, "experience": "none"})
        plan = _get(f"{base}/api/plan?token={token}")[2]
        for name, clips in study.scenarios.items():
            got = [_get(f"{base}/clips/{c}.html?token={token}") for c in clips]
            assert {status for status, _, _ in got} == {200}
            headers = [{k: v for k, v in h.items() if k.lower() != "date"} for _, h, _ in got]
            assert all(h == headers[0] for h in headers)
            assert "last-modified" not in {k.lower() for k in headers[0]}
            assert "etag" not in {k.lower() for k in headers[0]}
            bodies = [b for _, _, b in got]
            assert len({len(b) for b in bodies}) == 1
            outside = {
                re.sub(rb'__VISER_EMBED_DATA__ = "[^"]*"', b"", b).rstrip(b" ->!<") for b in bodies
            }
            assert len(outside) == 1
            recordings = [_decoded(b) for b in bodies]
            assert {r["durationSeconds"] for r in recordings} == {study.windows[name]}
            cameras = [[m for t, m in r["messages"] if "Camera" in m["type"]] for r in recordings]
            assert all(c == cameras[0] for c in cameras) and cameras[0]
            first = [
                [(m["type"], m.get("name")) for t, m in r["messages"] if t == 0] for r in recordings
            ]
            assert all(f == first[0] for f in first)
        for config in (*AGENTS, "attention-check", "demonstrator"):
            assert config.encode() not in plan
            assert all(config.encode() not in msgspec.msgpack.encode(_decoded(b)) for b in bodies)


def _watch(clips):
    return {c: {"seconds": SECONDS, "ended": True} for c in clips}


def test_participants_answer_once_through_the_real_server(fresh):
    study = Study.load(fresh)
    store = ResponseStore(fresh / "responses.sqlite")
    token, other = store.invite(2)
    with serving(create_study_app(fresh)) as base:
        for path in ("/docs", "/openapi.json", "/redoc"):
            assert _get(base + path)[0] == 404  # participants get the page and nothing else
        status, _, body = _get(f"{base}/api/intro?token=guessed-token-123456")
        assert status == 403 and b"unknown invitation" in body
        assert _get(f"{base}/api/intro")[0] == 403
        assert _get(f"{base}/api/plan?token={token}")[0] == 403  # consent comes first
        assert (
            _get(f"{base}/api/consent", {"token": token, "agree": True, "experience": "lots"})[0]
            == 400
        )
        assert (
            _get(f"{base}/api/consent", {"token": token, "agree": True, "experience": "none"})[0]
            == 200
        )
        status, _, body = _get(f"{base}/api/consent", {"token": token, "agree": False})
        assert status == 409 and b"already answered" in body
        intro = json.loads(_get(f"{base}/api/intro?token={token}")[2])
        assert intro["consented"] and intro["completion_code"] is None
        plan = json.loads(_get(f"{base}/api/plan?token={token}")[2])
        assert plan == json.loads(_get(f"{base}/api/plan?token={token}")[2])  # a reload keeps it
        assert {s["name"] for s in plan["scenarios"]} == set(SCENARIOS)
        first, second = plan["scenarios"]
        clips = first["clips"]
        answer = {"token": token, "scenario": first["name"], "ranking": clips, "shown": clips,
                  "watch": _watch(clips)}  # fmt: skip
        status, _, body = _get(f"{base}/api/responses", answer)
        assert status == 400 and b"loaded less than its length" in body  # never loaded
        for c in clips:
            _get(f"{base}/clips/{c}.html?token={token}")
        half = {**_watch(clips), clips[1]: {"seconds": 0.5, "ended": False}}
        status, _, body = _get(f"{base}/api/responses", {**answer, "watch": half})
        assert status == 400 and b"clip 2 has not been watched to its end" in body
        status, _, body = _get(f"{base}/api/responses", answer)
        assert status == 400 and b"loaded less than its length" in body  # too soon
        time.sleep(SECONDS)
        for bad, words in (
            ({"ranking": clips[:2]}, b"exactly once"),
            ({"shown": clips[:-1]}, b"the on-screen order"),
            ({"scenario": "nowhere"}, b"unknown scenario"),
        ):
            status, _, body = _get(f"{base}/api/responses", {**answer, **bad})
            assert status == 400 and words in body
        status, _, body = _get(f"{base}/api/responses", answer)
        assert status == 201 and json.loads(body)["completion_code"] is None
        status, _, body = _get(f"{base}/api/responses", {**answer, "ranking": clips[::-1]})
        assert status == 409 and b"cannot be changed" in body  # no overwriting
        # another participant's token cannot answer for this one, nor before consenting
        assert _get(f"{base}/api/responses", {**answer, "token": other})[0] == 403
        flood = {**answer, "ranking": clips * 100}  # refused by its size, before any check
        assert _get(f"{base}/api/responses", flood)[0] == 422
        for c in second["clips"]:
            _get(f"{base}/clips/{c}.html?token={token}")
        time.sleep(SECONDS)
        last = {**answer, "scenario": second["name"], "ranking": second["clips"],
                "shown": second["clips"][::-1], "watch": _watch(second["clips"])}  # fmt: skip
        status, _, body = _get(f"{base}/api/responses", last)
        code = json.loads(body)["completion_code"]
        assert status == 201 and re.fullmatch(r"[0-9A-F]{8}", code)
        assert json.loads(_get(f"{base}/api/intro?token={token}")[2])["completion_code"] == code
    (stored, _) = sorted(store.all(), key=lambda r: r["scenario"] != first["name"])
    assert stored["ranking"] == clips and stored["participant"] == 1  # a number, not the token
    assert token not in json.dumps(store.all())
    assert study.scenarios[first["name"]]


def test_invite_results_and_export_round_trip(fresh, tmp_path):
    study = Study.load(fresh)
    runner = CliRunner()
    result = runner.invoke(
        study_app, ["invite", str(fresh), "--count", "3", "--url", "https://x.org/s/"]
    )
    links = result.output.split()
    assert result.exit_code == 0 and len(links) == 3 and len(set(links)) == 3
    assert all(re.fullmatch(r"https://x\.org/s/\?token=[A-Za-z0-9_-]{22}", link) for link in links)
    result = runner.invoke(study_app, ["results", str(fresh), "--out", str(tmp_path / "r")])
    assert result.exit_code == 2 and "no responses" in result.stderr
    store = ResponseStore(fresh / "responses.sqlite")
    order = {"human-trace": 0, "rulemove": 1, "gamebot": 2, "attention-check": 3}
    rng = np.random.default_rng(0)
    for token in store.invite(6):
        store.consent(token, True, "none")
        for name, clips in study.scenarios.items():
            ranking = sorted(clips, key=lambda c: order[study.configs[c]])
            shown = [clips[i] for i in rng.permutation(len(clips))]
            watch = {c: {"seconds": float(rng.uniform(2, 3)), "ended": True} for c in clips}
            store.add(token, name, ranking, shown, watch)
    result = runner.invoke(study_app, ["results", str(fresh), "--out", str(tmp_path / "r")])
    assert result.exit_code == 0, result.output
    doc = json.loads((tmp_path / "r" / "results.json").read_text())
    worth = {c: r["plackett_luce_worth"] for c, r in doc["configurations"].items()}
    assert worth["human-trace"] > worth["rulemove"] > worth["gamebot"]
    assert doc["configurations"]["gamebot"]["mean_position"] == 3.0
    assert doc["responses"] == 12 and doc["participants"] == 6 and doc["warning"]
    assert (tmp_path / "r" / "ratings.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"

    result = runner.invoke(
        study_app, ["export", str(fresh), "--out", str(tmp_path / "responses.csv")]
    )
    assert result.exit_code == 0, result.output
    rows = list(csv.DictReader((tmp_path / "responses.csv").open()))
    assert len(rows) == 6 * len(study.configs)
    by_response = {}
    for row in rows:
        by_response.setdefault((int(row["participant"]), row["scenario"]), []).append(row)
    for r in store.all():  # the CSV rebuilds every stored response
        mine = by_response[(r["participant"], r["scenario"])]
        assert [x["clip"] for x in sorted(mine, key=lambda x: int(x["rank"]))] == r["ranking"]
        assert [x["clip"] for x in sorted(mine, key=lambda x: int(x["screen_position"]))] == r[
            "shown"
        ]
        for x in mine:
            assert x["configuration"] == study.configs[x["clip"]]
            assert float(x["watch_seconds"]) == pytest.approx(
                r["watch"][x["clip"]]["seconds"], abs=0.01
            )
            assert x["watched_to_end"] == "True" and x["experience"] == "none"
