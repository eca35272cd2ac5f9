"""The CS2 demo importer, on tables shaped like demoparser2's output.

No demo file can be downloaded here, so the tables are built by hand with demoparser2's column
names (parse_ticks props X, Y, Z, velocity_X..., yaw, pitch, is_alive, team_num, health,
armor_value, has_helmet, ducking, is_walking, is_airborne, active_weapon_name plus tick,
steamid, name; events with user_name / attacker_name columns)."""

import numpy as np
import pandas as pd
import pytest

from model.data.curate import curate
from model.data.importers import DEMO_PROPS, InputFormatError, demo_to_traces
from model.movement import encode


def tick_table():
    rows = []
    for tick in range(1000, 1000 + 64 * 4 + 1, 1):  # 64 Hz, 4 s after the plant at 1064
        t = (tick - 1000) / 64
        for name, steamid, team, x, vx in (
            ("alice", 1, 3, 250 + 200 * t, 200.0),
            ("bob", 2, 2, 412.5, 0.0),
        ):
            rows.append(
                {
                    "tick": tick,
                    "steamid": steamid,
                    "name": name,
                    "X": x,
                    "Y": 2287.5,
                    "Z": 96.03,
                    "velocity_X": vx,
                    "velocity_Y": 0.0,
                    "velocity_Z": 0.0,
                    "yaw": 0.0,
                    "pitch": 0.0,
                    "is_alive": True,
                    "team_num": team,
                    "health": 100,
                    "armor_value": 100,
                    "has_helmet": True,
                    "ducking": False,
                    "is_walking": False,
                    "is_airborne": False,
                    "active_weapon_name": "AK-47" if team == 2 else "M4A1-S",
                }
            )
    return pd.DataFrame(rows)


def events():
    return {
        "bomb_planted": pd.DataFrame([{"tick": 1064, "site": "A", "user_name": "bob"}]),
        "round_end": pd.DataFrame([{"tick": 1200, "winner": 3, "reason": "bomb_defused"}]),
        "player_death": pd.DataFrame(columns=["tick", "attacker_name", "user_name", "headshot"]),
        "weapon_fire": pd.DataFrame([{"tick": 1100, "user_name": "alice", "weapon": "m4a1"}]),
        "player_hurt": pd.DataFrame(columns=["tick", "attacker_name", "user_name", "dmg_health"]),
    }


def test_demo_tables_become_post_plant_traces(dust2):
    (trace,) = demo_to_traces({"map_name": "de_dust2"}, tick_table(), events())
    assert trace.meta["tick_rate"] == 16
    assert trace.n_ticks == (1200 - 1064) // 4 + 1  # plant to round end at 16 Hz
    assert trace.meta["scenario"]["bomb_position"] == [412.5, 2287.5, 96.03]  # the planter
    assert trace.result["winner"] == "CT" and trace.result["reason"] == "bomb_defused"
    assert [e["kind"] for e in trace.events] == ["shoot"]
    samples = curate(trace, dust2)
    assert (samples.labels[:20, 0, 0] == encode(0, 0)).all()  # alice runs +x
    assert np.allclose(samples.raw[0, 0, :3], [250 + 200, 2287.5, 96.03])


def test_wrong_map_and_missing_columns_are_named():
    with pytest.raises(InputFormatError, match="de_mirage"):
        demo_to_traces({"map_name": "de_mirage"}, tick_table(), events())
    table = tick_table().drop(columns=["velocity_X"])
    with pytest.raises(InputFormatError, match=r"lacks column\(s\) \['velocity_X'\]"):
        demo_to_traces({"map_name": "de_dust2"}, table, events())
    assert "velocity_X" in DEMO_PROPS


def test_a_file_that_is_not_a_demo(tmp_path):
    from model.data.importers import read_demo

    path = tmp_path / "fake.dem"
    path.write_bytes(b"HL2DEMO\0 truncated")
    with pytest.raises(InputFormatError, match="fake.dem: demoparser2 could not read it"):
        read_demo(path)
