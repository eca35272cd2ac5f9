"""Two minutes of `mlmove bench soak` (the README quotes the 60-minute run): viewers joining
and leaving, humans taking a player and letting go (some flooding), edits; no errors, no memory
growth, ticks on time."""

import logging
import os
import subprocess
import sys
import threading
import time

import pytest

from sandbox.bench.machine import Samples, rss_mib
from sandbox.bench.soak import LoggedErrors, bench_soak, stalls

STOLEN_SHARE = 0.02  # of the machine's busy time; the hour's soak here lost 11% in all


@pytest.mark.slow
def test_two_minutes_of_traffic_leave_no_errors_and_no_leak():
    result = bench_soak(minutes=2.0)
    stolen = result["cpu"]["stolen_ms"] > STOLEN_SHARE * result["cpu"]["machine_busy_ms"]
    if result["p99_tick_lag_ms"] > 20.0 and stolen:
        # the hypervisor ran someone else while the ticks waited: the machine was late, not
        # the service; the run is repeated once, and the second must pass
        result = bench_soak(minutes=2.0)
    assert result["errors"] == 0, result["first_errors"]
    assert result["rss_growth_percent"] < 10.0, result
    assert result["p99_tick_lag_ms"] <= 20.0, result  # the worst is the 60-minute run's figure
    assert result["cycles"] >= 10 and result["edits"] >= 5  # the traffic really ran


def test_late_ticks_are_grouped_into_stalls_with_the_traffic_before_them():
    late = [(100.00, 25.0), (100.01, 40.0), (100.02, 21.0), (105.0, 30.0)]
    events = [(99.0, "a viewer joins"), (104.5, "PUT /bombsite")]
    found = stalls(late, events, t0=90.0)
    assert found["stalls"] == 2
    worst, second = found["worst_stalls"]
    assert worst == {
        "at_s": 10.0,
        "worst_ms": 40.0,
        "late_ticks": 3,
        "after": ["a viewer joins, 1.00 s before"],
    }
    assert second["after"] == ["PUT /bombsite, 0.50 s before"] and second["late_ticks"] == 1
    assert stalls(late, [(97.0, "too early")], t0=90.0)["worst_stalls"][0]["after"] == []


def test_errors_the_service_logs_count_as_the_soaks_errors():
    with LoggedErrors().watching() as logged:
        logging.getLogger("asyncio").error("Task exception was never retrieved")
        logging.getLogger("uvicorn.error").warning("a warning is not an error")
    logging.getLogger("asyncio").error("after the run")
    assert logged.messages == ["log: Task exception was never retrieved"]


def test_cpu_samples_name_the_thread_that_kept_the_cpu_busy():
    stop = threading.Event()

    def spin():
        while not stop.is_set():
            sum(range(1000))

    busy = threading.Thread(target=spin, name="spinner")
    helper = subprocess.Popen([sys.executable, "-c", "while True: pass"])  # a busy viewer
    try:
        samples = Samples()
        samples.take(os.getpid(), helpers=(helper.pid,))
        started = time.time()
        busy.start()
        time.sleep(0.5)
        samples.take(os.getpid(), helpers=(helper.pid,))  # the soak samples from outside
        alone = rss_mib(os.getpid())
    finally:
        helper.kill()
        helper.wait()
    stop.set()
    busy.join()
    used = samples.between(started, started + 0.3, {busy.native_id: "spinner"})
    assert list(used["threads_ms"])[0] == "spinner" and used["threads_ms"]["spinner"] >= 300
    assert used["process_ms"] >= used["threads_ms"]["spinner"] and used["stolen_ms"] >= 0
    assert used["helpers_ms"] >= 300  # the helper's CPU, counted apart from the threads'
    assert used["machine_busy_ms"] >= 0.8 * (used["process_ms"] + used["helpers_ms"])
    assert alone + 3.0 < samples.rss_mib[-1] < 100_000.0  # this process's memory and the helper's
    assert Samples().between(0.0, 1.0, {}) is None  # nothing sampled yet
