"""Waiting in tests for something another thread or process does."""

import time


def wait_for(condition, timeout: float = 10.0, every: float = 0.1) -> None:
    """Poll `condition` until it holds; fail the test after `timeout` seconds."""
    deadline = time.time() + timeout
    while not condition():
        assert time.time() < deadline, "timed out"
        time.sleep(every)
