"""The `mlmove` command line: map render, visibility check, benchmark, errors."""

import json
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

import numpy as np
from PIL import Image
from typer.testing import CliRunner

from sandbox.bench.browser import free_port
from sandbox.cli import app

runner = CliRunner()


def test_help_lists_every_subcommand():
    result = runner.invoke(app, ["--help"])
    assert result.exit_code == 0
    for name in ("serve", "map", "bench"):
        assert name in result.output
    result = runner.invoke(app, ["map", "--help"])
    for name in ("build", "render", "check-visibility", "summary"):
        assert name in result.output


def test_render_draws_the_map_and_one_areas_visibility(tmp_path):
    plain, marked = tmp_path / "map.png", tmp_path / "area.png"
    assert runner.invoke(app, ["map", "render", "--out", str(plain), "--scale", "1"]).exit_code == 0
    result = runner.invoke(
        app, ["map", "render", "--out", str(marked), "--area", "1794", "--scale", "1"]
    )
    assert result.exit_code == 0, result.output
    a, b = (np.asarray(Image.open(p).convert("RGB")) for p in (plain, marked))
    assert a.shape == b.shape == (1024, 1024, 3)
    green = (b[..., 1] > 180) & (b[..., 0] < 100) & (b[..., 2] < 120)
    assert green.sum() > 2000 and ((a[..., 1] > 180) & (a[..., 0] < 100)).sum() < green.sum() / 10


def test_render_unknown_area_is_a_clear_error(tmp_path):
    out = tmp_path / "x.png"
    result = runner.invoke(app, ["map", "render", "--out", str(out), "--area", "61"])
    assert result.exit_code == 2
    assert "unknown nav area id(s) [61]" in result.output
    assert not out.exists()


def test_check_visibility_prints_scores(csknow):
    ref = csknow / "de_dust2.area.vis.gz"
    result = runner.invoke(app, ["map", "check-visibility", "--reference", str(ref), "--json"])
    assert result.exit_code == 0, result.output
    scores = json.loads(result.output)
    assert set(scores) >= {"precision", "recall", "f1"} and scores["f1"] >= 0.9


def test_check_visibility_missing_reference(tmp_path):
    missing = tmp_path / "none.vis.gz"
    result = runner.invoke(app, ["map", "check-visibility", "--reference", str(missing)])
    assert result.exit_code == 2 and "cannot read reference visibility" in result.output


def test_bench_map_prints_json():
    result = runner.invoke(app, ["bench", "map"])
    assert result.exit_code == 0, result.output
    figures = json.loads(result.output)
    assert figures["point_to_area_us"] > 0 and figures["los_45_pairs_ms"] > 0


def test_map_summary():
    result = runner.invoke(app, ["map", "summary"])
    info = json.loads(result.output)
    assert info["areas"] == 1118 and set(info["plant_positions"]) == {"A", "B"}


def test_serve_starts_the_sandbox_on_loopback(tmp_path):
    port = free_port()
    mlmove = Path(sys.executable).with_name("mlmove")
    proc = subprocess.Popen(
        [str(mlmove), "serve", "--port", str(port), "--data-dir", str(tmp_path / "data")],
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
    )
    try:
        page = None
        for _ in range(150):
            try:
                page = urllib.request.urlopen(f"http://127.0.0.1:{port}/", timeout=2).read()
                break
            except OSError:
                time.sleep(0.2)
        assert page is not None and b"MLMove sandbox" in page
        spec = json.loads(urllib.request.urlopen(f"http://127.0.0.1:{port}/openapi.json").read())
        assert "/api/sessions" in spec["paths"]

        def post(path, body):
            req = urllib.request.Request(
                f"http://127.0.0.1:{port}{path}", json.dumps(body).encode(), method="POST",
                headers={"Content-Type": "application/json"},
            )  # fmt: skip
            return json.loads(urllib.request.urlopen(req, timeout=30).read())

        sid = post("/api/sessions", {"default_source": "idle"})["id"]
        post(f"/api/sessions/{sid}/scenario", {"name": "kept"})
        assert (tmp_path / "data" / "scenarios" / "kept.json").exists()  # under --data-dir
    finally:
        proc.terminate()
        proc.wait(timeout=20)


def test_scenario_check_and_list(tmp_path):
    listed = runner.invoke(app, ["scenarios", "list"])
    assert listed.exit_code == 0 and "a_three_way_retake" in listed.output
    path = listed.output.split("\n")[0].split("\t")[1]
    result = runner.invoke(app, ["scenarios", "check", path])
    assert result.exit_code == 0 and "3 CT vs 2 T" in result.output
    bad = tmp_path / "bad.json"
    bad.write_text(
        json.dumps({"bombsite": "A", "players": [{"team": "CT", "position": [0, 0, 900]}]})
    )
    result = runner.invoke(app, ["scenarios", "check", str(bad)])
    assert result.exit_code == 2 and "nearest valid point is (150.0, -100.0, 44.0)" in result.output
