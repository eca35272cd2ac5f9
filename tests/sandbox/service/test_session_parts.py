"""The parts a Session is composed of, without a simulator: the clock, human takeover and the
clip recorder."""

import numpy as np
import pytest

from sandbox.service.clock import Clock, LagHistogram
from sandbox.service.errors import SessionError
from sandbox.service.human_input import HeldKeys
from sandbox.service.recording import Recorder
from sandbox.service.takeover import HUMAN_TIMEOUT, Takeover


def test_the_clock_refuses_speeds_out_of_range_before_changing_anything():
    clock = Clock()
    with pytest.raises(SessionError, match=r"speed must lie in 0.25..8.0"):
        clock.set(speed=20, paused=True)
    assert (clock.speed, clock.paused) == (1.0, False)
    clock.set(speed=2, paused=True)
    assert (clock.speed, clock.paused) == (2.0, True)


def test_the_lag_histogram_keeps_every_tick_of_a_long_run():
    lags = np.random.default_rng(0).exponential(1.0, 500_000)  # an hour and more at 128 Hz
    lags[:7] = [25.0, 40.0, 1e4, 80.0, 20.0, 31.0, 500.0]  # the stalls, first in the run
    histogram = LagHistogram()
    for lag in lags:
        histogram.add(lag)
    assert histogram.total == len(lags)
    for q in (50, 99, 99.9):
        assert 0 <= histogram.percentile(q) - np.percentile(lags, q) <= LagHistogram.BIN_MS
    assert histogram.over(20.0) == (lags >= 20.0).sum() == 7  # none forgotten
    assert LagHistogram().percentile(99) == 0.0


def test_takeover_switches_a_player_to_human_and_back():
    switched = []
    takeover = Takeover(lambda name, source: switched.append((name, source)))
    human = takeover.take("CT0", "gamebot")
    assert takeover.take("CT0", "human") is human  # taking again keeps the first source
    human.post(HeldKeys.parse({"seq": 3, "keys": ["w"], "dyaw": 2.0}))
    human.post(HeldKeys.parse({"seq": 4, "keys": ["w"], "dyaw": 1.0}))
    assert human.keys.seq == -1  # posted input waits for a tick
    takeover.apply(_Alive(), agents := _Agents())
    assert human.keys.seq == human.applied_seq == 4 and human.pending is None
    assert agents.commands["CT0"].forward == 1.0 and agents.commands["CT0"].yaw_delta == 3.0
    human.last_input -= 2 * HUMAN_TIMEOUT  # input stopped
    takeover.expire()
    assert switched == [("CT0", "human"), ("CT0", "gamebot")] and not takeover.humans


class _Alive:
    alive = [True]

    def slot(self, name):
        return 0


class _Agents:
    def __init__(self):
        self.commands = {}

    def set_human_command(self, name, command):
        self.commands[name] = command


def test_the_recorder_names_why_it_cannot_record():
    recorder = Recorder(clips=None)
    with pytest.raises(SessionError, match="no clip store"):
        recorder.start(lambda: None, tick=0, now=0.0, max_seconds=1.0)
    with pytest.raises(SessionError, match="not recording"):
        recorder.stop(0, trace=lambda: None, meta={})
    assert not recorder.active


def test_a_frame_gathered_just_before_the_recording_started_is_recorded(tmp_path):
    """The drawing thread may show a frame gathered a moment before a recording started."""
    from sandbox.service.clips import ClipStore
    from sandbox.view.scene import local_server

    server = local_server()
    try:
        recorder = Recorder(ClipStore(tmp_path))
        recorder.start(server.get_scene_serializer, tick=0, now=10.0, max_seconds=1.0)
        assert recorder.frame(9.99) is False  # no negative sleep (viser refuses one)
        assert recorder.frame(11.5) is True  # past the clip's length
    finally:
        server.stop()
