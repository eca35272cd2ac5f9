"""The awpy 1.x / ESTA JSON frame importer, on a small match written here."""

import json

import numpy as np
import pytest
from typer.testing import CliRunner

from model import features as F
from model.data.curate import curate
from model.data.importers import InputFormatError, awpy_to_traces
from model.movement import encode
from sandbox.cli import app
from simulator.trace import Trace


def player(name, x, y, vx=0.0, alive=True, z=96.03, weapon="M4A4"):
    return {
        "name": name,
        "x": x,
        "y": y,
        "z": z,
        "velocityX": vx,
        "velocityY": 0.0,
        "velocityZ": 0.0,
        "viewX": 0.0,
        "viewY": 350.0,
        "hp": 100 if alive else 0,
        "armor": 100,
        "hasHelmet": True,
        "isAlive": alive,
        "isDucking": False,
        "isWalking": False,
        "isAirborne": False,
        "activeWeapon": weapon,
    }


def match(map_name="de_dust2"):
    frames = []
    for k in range(25):  # a frame every 16 ticks (8 Hz) from the plant at tick 1000
        tick = 1000 + 16 * k
        ct = [player("alice", 250 + 200 * 16 * k / 128, 2287.5, vx=200.0)]
        t = [player("bob", 412.5, 2500.0, alive=k < 20, weapon="AK-47")]
        frames.append(
            {
                "tick": tick,
                "bombPlanted": True,
                "bombsite": "A",
                "ct": {"players": ct},
                "t": {"players": t},
            }
        )
    pre_plant = {"tick": 900, "ct": {"players": [player("alice", 0, 0)]}, "t": {"players": []}}
    return {
        "mapName": map_name,
        "tickRate": 128,
        "gameRounds": [
            {
                "roundNum": 7,
                "winningSide": "CT",
                "roundEndReason": "BombDefused",
                "bombEvents": [
                    {
                        "tick": 1000,
                        "bombAction": "plant",
                        "bombSite": "A",
                        "playerX": 1062.5,
                        "playerY": 2662.5,
                        "playerZ": 96.03,
                    }
                ],
                "weaponFires": [{"tick": 1100, "playerName": "alice"}],
                "damages": [
                    {
                        "tick": 1300,
                        "attackerName": "alice",
                        "victimName": "bob",
                        "hpDamageTaken": 100,
                        "hitGroup": "Head",
                    }
                ],
                "kills": [
                    {"tick": 1300, "attackerName": "alice", "victimName": "bob", "isHeadshot": True}
                ],
                "frames": [pre_plant] + frames,
            },
            {"roundNum": 8, "bombEvents": [], "frames": []},
        ],
    }


def test_post_plant_frames_become_a_16_hz_trace(dust2):
    (trace,) = awpy_to_traces(match())  # round 8 had no plant
    assert trace.meta["tick_rate"] == 16 and trace.meta["round"] == 7
    assert trace.n_ticks == 49  # 24 frames × 16 ticks = 3 s at 16 Hz, both ends included
    x = trace.column("x")[:, 0]
    assert np.allclose(np.diff(x), 200.0 / 16)  # interpolated between the 8 Hz frames
    assert trace.column("pitch")[0, 0] == pytest.approx(-10.0)  # 350° is 10° up
    assert trace.column("weapon")[0, 5] == 0 and trace.column("weapon")[0, 0] == 1  # ak47, m4a4
    kinds = [(e["kind"], e["tick"], e["source"]) for e in trace.events]
    assert kinds == [("shoot", 12, "CT0"), ("hurt", 38, "CT0"), ("elimination", 38, "CT0")]
    assert trace.result == {"winner": "CT", "reason": "bomb_defused", "end_tick": 48}


def test_imported_rounds_are_labelled_like_our_own(dust2):
    (trace,) = awpy_to_traces(match())
    samples = curate(trace, dust2, strategy=0)
    assert len(samples) == 49  # every frame: the CT lives on after bob dies at frame 20
    assert samples.alive[:40, 5].all() and not samples.alive[40:, 5].any()
    assert (samples.labels[:30, 0, 0] == encode(0, 0)).all()  # running +x
    assert (samples.labels[:30, 5, 0] == 0).all()  # standing
    assert (samples.raw[:, :, F.RAW_NAMES.index("strategy")] == 0).all()  # strategy: save


def test_cli_writes_traces_and_errors_name_the_problem(tmp_path):
    path = tmp_path / "m.json"
    path.write_text(json.dumps(match()))
    result = CliRunner().invoke(app, ["data", "import-awpy", str(path), "--out", str(tmp_path)])
    assert result.exit_code == 0, result.output
    assert Trace.load(tmp_path / "m-r7.parquet").n_ticks == 49
    with pytest.raises(InputFormatError, match="only de_dust2"):
        awpy_to_traces(match("de_inferno"))
    with pytest.raises(InputFormatError, match="no 'gameRounds'"):
        awpy_to_traces({"mapName": "de_dust2"})
    broken = match()
    del broken["gameRounds"][0]["frames"][3]["ct"]["players"][0]["velocityX"]
    with pytest.raises(InputFormatError, match="lacks field 'velocityX'"):
        awpy_to_traces(broken)
    path.write_text("{")
    result = CliRunner().invoke(app, ["data", "import-awpy", str(path), "--out", str(tmp_path)])
    assert result.exit_code == 2 and "m.json" in result.output
