"""The bait rule (model.bait) in the demonstrator's play and in the data trained on it."""

import dataclasses

import numpy as np

from model.bait import BAIT_SPACING, MIN_LEAD
from model.config import ModelConfig
from model.data.curate import curate
from model.data.store import DatasetWriter
from model.net import MovementModel
from model.train import evaluate
from sandbox.agents import AgentSystem
from simulator.constants import TICK_RATE
from simulator.sim import Simulator

PLAYERS = [  # push_bait_spacing's start: the pusher, the bait, a T (dead)
    {"team": "CT", "position": [1162.5, 1087.5, -1.44], "yaw": 90.0},
    {"team": "CT", "position": [1100.0, 487.5, 5.16], "yaw": 90.0},
    {"team": "T", "position": [400.0, -762.5, 0.03]},
]


class HeldPusher:
    """A round on that start of the demonstrator with the bait rule and without waypoint
    waits or the push rule, the pusher (CT0) held at its start until release()."""

    def __init__(self, world):
        self.sim = Simulator(world)
        obs = self.sim.reset({"bombsite": "A", "players": PLAYERS}, seed=0)
        self.agents = AgentSystem(world, default_source="demonstrator", seed=0)
        self.agents.reset(obs)
        self.sim.set_state(players={"T0": {"alive": False}})
        self.sim.step(self.agents.act(self.sim.observe()))
        demo = self.agents.instances[("CT", "demonstrator")]
        demo.config = dataclasses.replace(
            demo.config, wait_probability=0.0, bait=True, push_spacing=0.0
        )
        self.state = demo.state
        self.state["CT0"]["delay_until"] = np.inf
        self.state["CT1"].update(delay_until=0.0, wait_until=0.0)

    def release(self) -> None:
        self.state["CT0"]["delay_until"] = 0.0

    def play(self, seconds: float) -> list[float]:
        """Step; the pusher's lead on the bait after each tick."""
        leads = []
        for _ in range(round(seconds * TICK_RATE)):
            self.sim.step(self.agents.act(self.sim.observe()))
            leads.append(lead(self.sim.observe()))
        return leads


def lead(obs) -> float:
    """How much nearer the bomb the pusher is than the bait, in a straight line."""
    to_bomb = np.linalg.norm(obs.position[:2] - obs.bomb_position, axis=1)
    return float(to_bomb[1] - to_bomb[0])


def test_a_bait_stands_behind_its_stalled_leader_and_follows_when_it_goes(dust2):
    """The bait walks up to the held pusher and stops between MIN_LEAD and BAIT_SPACING
    behind it; released, the pusher walks on and the bait follows without closing in."""
    game = HeldPusher(dust2)
    assert lead(game.sim.observe()) > BAIT_SPACING + 200
    game.play(5.0)
    obs = game.sim.observe()
    assert np.hypot(*obs.velocity[1, :2]) < 5.0  # the bait stands
    assert MIN_LEAD - 50 < lead(obs) < BAIT_SPACING
    bait_at = obs.position[1].copy()
    game.release()
    leads = game.play(4.0)
    assert np.linalg.norm(game.sim.observe().position[1, :2] - bait_at[:2]) > 300  # followed
    assert min(leads) > MIN_LEAD - 80


def test_training_data_marks_the_bait_waits_the_demonstrator_played(dust2, tmp_path):
    """The mask the loader computes from stored positions (what --bait-weight weights and
    `model evaluate` scores) falls on the bait's waits: nearly all of them labelled "stand
    still"."""
    game = HeldPusher(dust2)
    game.play(4.0)
    game.release()
    game.play(4.0)
    samples = curate(game.sim.trace(), dust2)
    writer = DatasetWriter(tmp_path / "ds", source="test", split_seed=0, test_fraction=0.0)
    writer.add("held", samples)
    writer.close()
    model = MovementModel(ModelConfig(layers=1, width=32, feed_forward=64, history=True))
    scores = evaluate(model, tmp_path / "ds", 64, splits=("train",))
    assert 0.15 < scores["bait_share"] < 0.5  # the bait's waits among both CTs' labels
    assert scores["bait_stand_still_share"] > 0.9
    assert 0.0 < scores["bait_p_stand_still"] < 1.0
    assert scores["follow_share"] > 0.0 and scores["follow_stand_still_share"] < 0.5
