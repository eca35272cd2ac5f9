"""Demonstrator self-play into a dataset (resumable) and the dataset statistics."""

import json

import numpy as np
from PIL import Image
from typer.testing import CliRunner

from model.data.store import iterate_batches, read_manifest
from sandbox.cli import app

runner = CliRunner()


def test_generate_resumes_and_stats_draw_pictures(tmp_path):
    out = tmp_path / "ds"
    result = runner.invoke(app, ["data", "generate", "--rounds", "2", "--out", str(out)])
    assert result.exit_code == 0, result.output
    first = read_manifest(out)
    assert [r["id"] for r in first["rounds"]] == ["0-0", "0-1"]
    result = runner.invoke(app, ["data", "generate", "--rounds", "5", "--out", str(out)])
    manifest = read_manifest(out)
    assert [r["id"] for r in manifest["rounds"]] == [f"0-{k}" for k in range(5)]  # resumed
    assert manifest["rounds"][:2] == first["rounds"]
    assert all(
        r["result"] in {"bomb_exploded", "bomb_defused", "offense_eliminated"}
        for r in manifest["rounds"]
    )
    n = sum(
        len(b["tokens"]) for split in ("train", "test") for b in iterate_batches(out, split, 64)
    )
    assert n == manifest["counts"]["samples"] > 0

    result = runner.invoke(app, ["data", "stats", str(out), "--out", str(tmp_path / "stats")])
    assert result.exit_code == 0, result.output
    summary = json.loads(result.output)
    assert summary["rounds"] == 5 and 0 <= summary["stand_still_fraction"] <= 1
    for team in ("CT", "T"):  # the demonstrator keeps a stand and keeps a run
        still_next = summary["still_next"][team]
        assert still_next["after_standing"] > 0.7 and still_next["after_moving"] < 0.3
        assert summary["against_path"][team] < 0.1  # its labels are where it went
    for name in (
        "density_starts",
        "density_everywhere",
        "alive_at_start",
        "round_lengths",
        "movement_classes",
    ):
        image = np.asarray(Image.open(tmp_path / "stats" / f"{name}.png").convert("L"))
        assert image.std() > 5  # something was drawn


def test_against_path_counts_labels_pointing_back_the_way_the_player_came():
    from model.data.labels import MISSING
    from model.movement import STAND_STILL, encode
    from sandbox.data.stats import _against_path

    samples = 40  # one round, a CT and a T walking +x at 160 units/s
    raw = np.zeros((samples, 2, 5))
    raw[:, :, 0] = np.arange(samples)[:, None] * 10.0
    raw[:, 1, 4] = 1.0
    alive = np.ones((samples, 2), dtype=bool)
    labels = np.full((samples, 2, 3), MISSING)
    labels[:, 0, 0] = encode(0)  # the CT told to keep going east
    labels[:, 1, 0] = np.where(np.arange(samples) % 2, encode(8), STAND_STILL)  # the T: west
    counts = _against_path(raw, alive, labels, np.zeros(samples, int), np.arange(samples) * 4)
    ahead = samples - 8  # labels with 0.5 s of round after them
    assert counts.tolist() == [[ahead, 0], [ahead // 2, ahead // 2]]
    counts = _against_path(raw, alive, labels, np.arange(samples) // 20, np.arange(samples) * 4)
    assert counts[0, 0] == samples - 16  # no pair spans two rounds


def test_generate_rejects_a_bad_start_folder(tmp_path):
    for starts, message in (
        (str(tmp_path / "missing"), "is neither 'retakes' nor a folder of scenario files"),
        ("retakes:-1", "want SOURCE[:WEIGHT], weight > 0"),
    ):
        result = runner.invoke(
            app,
            ["data", "generate", "--rounds", "1", "--out", str(tmp_path), "--starts", starts],
        )
        assert result.exit_code == 2 and message in result.output, result.output
    assert not (tmp_path / "manifest.json").exists()
    result = runner.invoke(
        app, ["data", "stats", str(tmp_path / "none"), "--out", str(tmp_path / "s")]
    )
    assert result.exit_code == 2 and "no manifest.json" in result.output


def test_every_round_id_gets_its_own_start():
    from sandbox.data.generate import StartMix, round_seed

    seeds = [round_seed(f"0-{i}") for i in range(6000, 6100)]
    assert len(set(seeds)) == 100  # ids sharing a prefix must not share a seed
    mix = StartMix.parse("retakes")
    starts = {mix.draw(np.random.default_rng(s))[1].model_dump_json() for s in seeds[:20]}
    assert len(starts) > 5


def test_a_start_mixture_draws_from_each_source_by_weight(tmp_path):
    from sandbox.data.generate import StartMix

    folder = tmp_path / "pool"
    folder.mkdir()
    for i in range(3):
        scenario = {"bombsite": "B", "players": [{"team": "CT", "position": [-1424, 2560 + i, 1]}]}
        (folder / f"s{i}.json").write_text(json.dumps(scenario))
    mix = StartMix.parse(f"{folder}:3,retakes")
    assert mix.sources == ((str(folder), 3.0), ("retakes", 1.0))
    rng = np.random.default_rng(0)
    labels = [mix.draw(rng)[0] for _ in range(400)]
    assert 0.68 < 1 - labels.count("retakes") / 400 < 0.82  # 3 : 1
    assert {"s0.json", "s1.json", "s2.json"} <= set(labels)


def test_the_rule_switches_reach_both_teams_demonstrators_and_the_manifest(tmp_path):
    """--bait and --push-spacing set the rules for every style, in self-play and in DAgger's
    shadows, and the manifest says so; without them the styles are as bundled."""
    from sandbox.data.generate import STYLES, style_options

    for style in STYLES:
        rules = {"bait": True, "push_spacing": 0.0}
        options = style_options("demonstrator", (style, style), rules)
        assert all(o["config"].bait and not o["config"].push_spacing for o in options.values())
        plain = style_options("demonstrator", (style, style))
        assert [o["config"] for o in plain.values()] == [STYLES[style]] * 2
    out = tmp_path / "ds"
    run = ["data", "generate", "--rounds", "1", "--out", str(out), "--bait", "--push-spacing", "0"]
    result = CliRunner().invoke(app, run)
    assert result.exit_code == 0, result.output
    (entry,) = json.loads((out / "manifest.json").read_text())["rounds"]
    assert entry["bait"] is True and entry["push_spacing"] == 0.0
    result = CliRunner().invoke(app, [*run[:-1], "-5"])
    assert result.exit_code == 2 and "--push-spacing" in result.output
