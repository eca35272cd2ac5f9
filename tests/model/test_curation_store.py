"""Curation of traces into samples, the sharded dataset, its split and its loader."""

import copy
import json

import numpy as np
import pytest

from model import features as F
from model.data.curate import CurationError, curate
from model.data.labels import MISSING
from model.data.store import DatasetError, DatasetWriter, iterate_batches, read_manifest, split_of
from model.movement import encode


def test_samples_at_16_hz_while_a_ct_lives(dust2, scripted):
    s = curate(scripted, dust2)
    # 16 Hz to the end: past tick 256, when the T dies, the CT must still go and defuse
    assert s.tick.tolist() == list(range(0, len(scripted.pf), 8))
    assert s.raw.shape == (49, 10, F.N_RAW) and s.alive[:, 0].all()
    assert s.alive[s.tick <= 256, 5].all() and not s.alive[s.tick > 256, 5].any()
    assert (s.labels[s.tick > 256, 5] == MISSING).all()  # the dead are not labelled


def test_labels_come_from_velocity(dust2, scripted):
    s = curate(scripted, dust2)
    running_north = encode(4, 0)
    assert (s.labels[16:28, 0, 0] == running_north).all()  # at full speed after 0.5 s
    assert (s.labels[0, 5] == 0).all()  # the T stands still
    assert (s.labels[-2:, 0] == MISSING).all()  # t + 250 ms is past the end: dropped
    assert (s.labels[:, 1:5] == MISSING).all()  # empty slots


def test_feature_values(dust2, scripted):
    s = curate(scripted, dust2)
    raw = dict(zip(F.RAW_NAMES, np.moveaxis(s.raw, -1, 0), strict=True))
    # CT fired in the first step: known from tick 1, so 7 ticks ago at the second sample
    assert raw["since_shot"][0, 0] == 1.0 and raw["since_shot"][1, 5] == 1.0
    assert raw["since_shot"][1, 0] == pytest.approx(7 / 128 / F.SINCE_SCALE)
    assert raw["bomb_time_left"][0, 0] == pytest.approx(30 / 40)
    assert raw["bomb_time_left"][16, 0] == pytest.approx((30 - 1) / 40)
    assert (raw["site_a"][:, 0] == 1).all() and (raw["strategy"] == 1).all()
    assert (raw["since_enemy_visible_no_fov"] == 1.0).all()  # T spawn is out of sight
    assert np.allclose(s.raw[:, 0, :3], scripted.positions[s.tick, 0])


def test_curation_errors_name_the_problem(dust2, scripted):
    scripted.meta["map"] = "de_inferno"
    with pytest.raises(CurationError, match="de_inferno"):
        curate(scripted, dust2)
    scripted.meta["map"] = "de_dust2"
    saved = scripted.meta.pop("scenario")
    with pytest.raises(CurationError, match="bombsite"):
        curate(scripted, dust2)
    scripted.meta["scenario"] = saved


def test_split_is_by_round_seeded_and_stable():
    ids = [f"0-{i}" for i in range(2000)]
    splits = [split_of(r, 7, 0.2) for r in ids]
    assert 0.17 < splits.count("test") / len(ids) < 0.23
    assert splits == [split_of(r, 7, 0.2) for r in reversed(ids)][::-1]
    assert splits != [split_of(r, 8, 0.2) for r in ids]


def test_writer_loader_round_trip_and_resume(dust2, scripted, tmp_path, monkeypatch):
    import model.data.store as store

    monkeypatch.setattr(store, "SHARD_SAMPLES", 50)
    s = curate(scripted, dust2)
    writer = DatasetWriter(tmp_path / "ds", source="test", split_seed=1)
    for i in range(6):
        writer.add(f"r{i}", s, {"note": i})
    writer.close()
    manifest = read_manifest(tmp_path / "ds")
    assert manifest["counts"]["samples"] == 6 * len(s) and len(manifest["shards"]) == 3
    assert DatasetWriter(tmp_path / "ds", source="test").done == {f"r{i}" for i in range(6)}
    seen = 0
    for split in ("train", "test"):
        for batch in iterate_batches(tmp_path / "ds", split, batch_size=16, seed=3):
            assert batch["tokens"].shape[1:] == (10, F.N_FEATURES)
            assert batch["labels"].dtype == np.int64
            seen += len(batch["tokens"])
    assert seen == 6 * len(s)
    test_rounds = {r["id"] for r in manifest["rounds"] if r["split"] == "test"}
    train_rounds = {r["id"] for r in manifest["rounds"] if r["split"] == "train"}
    assert not test_rounds & train_rounds


def test_a_round_with_no_living_ct_writes_beside_normal_rounds(dust2, scripted, tmp_path):
    dead = copy.deepcopy(scripted)
    dead.column("alive")[:, 0] = 0  # the only CT is dead from the start: no samples
    empty = curate(dead, dust2)
    assert len(empty) == 0 and empty.raw.shape[1:] == (10, F.N_RAW)
    writer = DatasetWriter(tmp_path / "ds", source="test")
    writer.add("dead", empty, {})
    writer.add("normal", curate(scripted, dust2), {})
    writer.close()
    assert read_manifest(tmp_path / "ds")["counts"]["samples"] == len(curate(scripted, dust2))


def test_foreign_or_broken_datasets_are_rejected(tmp_path):
    with pytest.raises(DatasetError, match="no manifest.json"):
        read_manifest(tmp_path)
    (tmp_path / "manifest.json").write_text(
        json.dumps({"schema": 1, "raw_schema": 99, "label_schema": 1})
    )
    with pytest.raises(DatasetError, match="raw_schema is 99"):
        read_manifest(tmp_path)
    # labels from before released keys stood still (labels.coasting) are another schema
    (tmp_path / "manifest.json").write_text(
        json.dumps({"schema": 1, "raw_schema": F.RAW_SCHEMA, "label_schema": 1})
    )
    with pytest.raises(DatasetError, match="label_schema is 1, this code reads 2"):
        read_manifest(tmp_path)
    with pytest.raises(DatasetError, match="split must be"):
        next(iterate_batches(tmp_path, "validation", 8))


def test_a_defusing_player_is_not_labelled_and_every_token_knows_the_bomb(dust2):
    from simulator.sim import Simulator
    from tests.simulator.helpers import make_scenario, open_ground

    ground = open_ground(dust2)
    t_spawn = dust2.centres[dust2.areas_of_place("TSpawn")[0]]
    sim = Simulator(dust2)
    sim.reset(
        make_scenario(
            [{"team": "CT", "position": tuple(ground)}, {"team": "T", "position": tuple(t_spawn)}],
            bomb_position=tuple(ground + [30.0, 0.0, 0.0]),
        )
    )
    sim.step({"CT0": {"forward": 1.0}})
    sim.run(63)  # walks for 0.5 s
    sim.step({"CT0": {"use": True}})
    sim.run(127)  # then defuses for 1 s
    trace = sim.trace()
    s = curate(trace, dust2)
    start = int(np.argmax(trace.column("defusing")[:, 0] == 1))
    assert 64 <= start <= 80
    assert (s.labels[s.tick < start - 32, 0] != MISSING).all()  # t + 250 ms before it
    assert (s.labels[s.tick >= start, 0] == MISSING).all()
    raw = dict(zip(F.RAW_NAMES, np.moveaxis(s.raw, -1, 0), strict=True))
    bomb = sim.observe().bomb_position
    assert np.allclose(np.stack([raw[f"bomb_{c}"] for c in "xyz"], -1), bomb)  # every player
