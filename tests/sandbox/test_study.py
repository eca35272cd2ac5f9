"""The user study end to end on short clips: creation, the page API, responses, the analysis."""

import dataclasses
import json
import math
import re
import shutil

import numpy as np
import pytest
from fastapi.testclient import TestClient
from scipy import stats
from typer.testing import CliRunner

from sandbox.cli.study import study_app
from sandbox.study import ResponseStore, Study
from sandbox.study.app import create_study_app
from sandbox.study.results import dunn, holm, rate
from sandbox.view.offline import play_round
from simulator.scenario import bundled_scenarios, parse_scenario

SCENARIOS = ("a_three_way_retake", "b_two_vs_one_late")
AGENTS = ("rulemove", "gamebot", "human-trace")


def _human_trace(world, name: str):
    """A stand-in for an imported human round: the demonstrator's, thinned to 16 Hz."""
    trace = play_round(
        world, parse_scenario(bundled_scenarios()[name]), "demonstrator", max_seconds=2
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
    for name in SCENARIOS:
        _human_trace(dust2, name).save(root / "humans" / f"{name}.parquet")
    args = ["create", "--scenarios", ",".join(SCENARIOS), "--agents", ",".join(AGENTS)]
    args += ["--out", str(root / "s"), "--max-seconds", "2", "--human-traces", str(root / "humans")]
    result = CliRunner().invoke(study_app, args)
    assert result.exit_code == 0, result.output
    return root / "s"


@pytest.fixture
def fresh(study_dir, tmp_path):
    """A copy of the study with no responses yet."""
    return shutil.copytree(study_dir, tmp_path / "s")


def test_create_writes_unlabeled_clips(study_dir):
    doc = json.loads((study_dir / "study.json").read_text())
    assert [s["name"] for s in doc["scenarios"]] == list(SCENARIOS)
    ids = [c for s in doc["scenarios"] for c in s["clips"]]
    assert sorted(doc["configs"]) == sorted(ids) and len(set(ids)) == 6
    for s in doc["scenarios"]:  # one clip per configuration and scenario
        assert sorted(doc["configs"][c] for c in s["clips"]) == sorted(AGENTS)
    names = sorted(p.name for p in (study_dir / "clips").iterdir())
    assert names == sorted(f"{i}.{ext}" for i in ids for ext in ("html", "viser"))
    assert all(re.fullmatch(r"[0-9a-f]{16}", i) for i in ids)
    page = (study_dir / "clips" / f"{ids[0]}.html").read_text()
    assert "__VISER_EMBED_DATA__" in page and "<title>Clip</title>" in page
    assert not list(study_dir.parent.glob(".*partial*"))  # the temporary folder was renamed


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
    assert (
        result.exit_code == 2 and f"no human trace for scenario '{SCENARIOS[0]}'" in result.stderr
    )
    result = runner.invoke(
        study_app, ["create", "--scenarios", "nowhere", "--agents", "rulemove,gamebot"]
    )
    assert result.exit_code == 2
    assert not (tmp_path / "s").exists()


def test_page_api_never_sends_configurations(study_dir):
    study = Study.load(study_dir)
    client = TestClient(create_study_app(study_dir))
    assert "study.js" in client.get("/").text
    plan = client.get("/api/plan", params={"participant": "p1"})
    assert plan.status_code == 200
    for config in AGENTS:
        assert config not in plan.text
    body = plan.json()
    assert body["participant"] == "p1" and body["done"] == []
    assert sorted(s["name"] for s in body["scenarios"]) == sorted(SCENARIOS)
    for s in body["scenarios"]:
        assert sorted(s["clips"]) == sorted(study.scenarios[s["name"]])
    assert client.get("/api/plan", params={"participant": "p1"}).json() == body  # stable
    orders = {
        tuple(
            c
            for s in client.get("/api/plan", params={"participant": f"q{k}"}).json()["scenarios"]
            for c in s["clips"]
        )
        for k in range(8)
    }
    assert len(orders) > 1  # participants see different orders
    assert re.fullmatch(r"[0-9a-f]{12}", client.get("/api/plan").json()["participant"])
    clip = client.get(f"/clips/{next(iter(study.configs))}.html")
    assert clip.status_code == 200 and clip.headers["content-type"].startswith("text/html")
    assert b"rulemove" not in clip.content and b"gamebot" not in clip.content
    for bad in ("study.json", "..%2Fstudy.json", "0123456789abcdef.html"):
        assert client.get(f"/clips/{bad}").status_code == 404


def test_responses_are_validated_and_stored(fresh):
    study = Study.load(fresh)
    client = TestClient(create_study_app(fresh))
    name = SCENARIOS[0]
    clips = list(study.scenarios[name])

    def post(**changes):
        return client.post(
            "/api/responses",
            json={"participant": "p1", "scenario": name, "ranking": clips} | changes,
        )

    assert post().status_code == 201
    assert post(ranking=clips[::-1]).json()["done"] == [name]  # a resubmission replaces
    for bad, words in (
        ({"ranking": clips[:2]}, "exactly once"),
        ({"ranking": [clips[0], *clips[:2]]}, "exactly once"),
        ({"ranking": [*clips[:2], study.scenarios[SCENARIOS[1]][0]]}, "exactly once"),
        ({"scenario": "nowhere"}, "unknown scenario"),
        ({"participant": "no spaces"}, "participant id"),
    ):
        response = post(**bad)
        assert response.status_code == 400 and words in response.json()["detail"]
    assert client.post("/api/responses", json={"participant": "p1"}).status_code == 422
    stored = ResponseStore(fresh / "responses.sqlite").all()
    assert stored == [{"participant": "p1", "scenario": name, "ranking": clips[::-1]}]
    assert client.get("/api/plan", params={"participant": "p1"}).json()["done"] == [name]


def test_trueskill_ranks_a_winner_above_a_loser():
    ratings = rate([["good", "x", "y", "bad"], ["good", "y", "x", "bad"]] * 5)
    assert ratings["good"].mu > max(ratings["x"].mu, ratings["y"].mu)
    assert ratings["bad"].mu < min(ratings["x"].mu, ratings["y"].mu)
    assert ratings["good"].sigma < 25 / 3


def test_dunn_matches_the_hand_computed_statistic():
    # pooled 1 1 2 2 3 3 -> ranks 1.5 1.5 3.5 3.5 5.5 5.5; mean ranks 13/6 and 29/6;
    # spread 6·7/12 - 3·(2³-2)/(12·5) = 3.2; se = sqrt(3.2·(1/3 + 1/3)); z = -(8/3)/se
    (pair,) = dunn([np.array([1.0, 1, 2]), np.array([2.0, 3, 3])])
    assert pair["z"] == pytest.approx(-math.sqrt(10 / 3))
    assert pair["p"] == pytest.approx(2 * stats.norm.sf(math.sqrt(10 / 3)))
    assert pair["p_holm"] == pytest.approx(pair["p"])  # one comparison: nothing to adjust
    h = stats.kruskal([1, 1, 2], [2, 3, 3]).statistic  # two groups: z² is Kruskal–Wallis H
    assert pair["z"] ** 2 == pytest.approx(h)
    pairs = dunn([np.array([1.0, 2, 3]), np.array([4.0, 5, 6]), np.array([7.0, 8, 9])])
    assert [(d["a"], d["b"]) for d in pairs] == [(0, 1), (0, 2), (1, 2)]
    assert [d["p_holm"] for d in pairs] == pytest.approx(holm([d["p"] for d in pairs]))


def test_holm_steps_down_and_caps_at_one():
    assert holm([0.01, 0.04, 0.03]) == pytest.approx([0.03, 0.06, 0.06])
    assert holm([0.5, 0.6]) == pytest.approx([1.0, 1.0])


def test_results_command_writes_json_and_png(fresh, tmp_path):
    study = Study.load(fresh)
    runner = CliRunner()
    result = runner.invoke(study_app, ["results", str(fresh), "--out", str(tmp_path / "r")])
    assert result.exit_code == 2 and "no responses" in result.stderr
    store = ResponseStore(fresh / "responses.sqlite")
    order = {"human-trace": 0, "rulemove": 1, "gamebot": 2}
    for k in range(6):
        for name, clips in study.scenarios.items():
            store.add(f"p{k}", name, sorted(clips, key=lambda c: order[study.configs[c]]))
    result = runner.invoke(study_app, ["results", str(fresh), "--out", str(tmp_path / "r")])
    assert result.exit_code == 0, result.output
    doc = json.loads((tmp_path / "r" / "results.json").read_text())
    mu = {c: r["mu"] for c, r in doc["configurations"].items()}
    assert mu["human-trace"] > mu["rulemove"] > mu["gamebot"]
    assert doc["configurations"]["gamebot"]["mean_position"] == 3.0
    assert doc["responses"] == 12 and doc["participants"] == 6
    assert doc["kruskal_wallis"]["p"] < 0.001 and len(doc["dunn"]) == 3
    assert (tmp_path / "r" / "ratings.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
