"""The Ray backend on a local Ray instance started here (2 CPUs): the same evaluation as the
process pool, a killed worker's task retried with every trace kept once, and a data run that
resumes after an interrupt."""

import importlib.util
import json
import os
import re
import shutil
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest
from typer.testing import CliRunner

from model.data.store import read_manifest
from sandbox.cli import app
from sandbox.eval.agents import parse_agents
from sandbox.eval.ray_backend import RayExecutor
from sandbox.eval.runner import RunConfig, plan, play
from simulator.scenario import bundled_scenarios, parse_scenario

# ray itself is imported inside the tests that use it, never when the tests are collected
HAVE_RAY = importlib.util.find_spec("ray") is not None
pytestmark = [
    pytest.mark.slow,
    pytest.mark.skipif(
        not HAVE_RAY, reason="the cluster extra is not installed: pip install -e '.[cluster]'"
    ),
]
LATENCY = {
    "ten_players": {k: 1.0 for k in ("median_ms", "iqr_ms", "p1_ms", "p10_ms", "p90_ms", "p99_ms")}
}
TIMING = ("play", "latency", "load_average")  # what differs between any two runs


@pytest.fixture(scope="module")
def local_ray():
    executor = RayExecutor(2)
    yield executor
    executor.close()


@pytest.fixture
def four_scenarios(tmp_path):
    folder = tmp_path / "scenarios"
    folder.mkdir()
    for k, path in enumerate(bundled_scenarios().values()):
        shutil.copy(path, folder)
        later = parse_scenario(path).model_copy(update={"time_left": 25.0})
        (folder / f"later{k}.json").write_text(later.model_dump_json())
    assert len(list(folder.glob("*.json"))) == 4
    return folder


def _eval(scenarios, out, latency, *extra):
    args = ["eval", "--scenarios", str(scenarios), "--agents", "rulemove,gamebot",
            "--iterations", "1", "--workers", "2", "--out", str(out), "--max-seconds", "2",
            "--rollout-rounds", "2", "--latency", str(latency), "--no-progress",
            *extra]  # fmt: skip
    result = CliRunner().invoke(app, args)
    assert result.exit_code == 0, result.output
    metrics = json.loads((out / "metrics.json").read_text())
    traces = {p.relative_to(out): p.read_bytes() for p in out.rglob("*.parquet")}
    return {k: v for k, v in metrics.items() if k not in TIMING}, traces


def test_ray_plays_the_same_evaluation_as_the_process_pool(local_ray, four_scenarios, tmp_path):
    latency = tmp_path / "latency.json"
    latency.write_text(json.dumps(LATENCY))
    pool = _eval(four_scenarios, tmp_path / "pool", latency)
    shipped = _eval(four_scenarios, tmp_path / "ray", latency, "--executor", "ray")
    shared = _eval(
        four_scenarios, tmp_path / "shared", latency, "--executor", "ray", "--shared-output"
    )
    assert len(pool[1]) == 4 * 4  # 4 scenarios × (2 configurations, noise floor, reference)
    assert shipped == pool and shared == pool  # every trace byte for byte, every metric
    import ray

    assert ray.is_initialized()  # the command used this instance and left it running


def _die_once(task):
    """Kill this worker the first time a task is tried (its marker file not yet there)."""
    marker, value = task
    if not os.path.exists(marker):
        open(marker, "w").close()
        os._exit(1)
    return value


def test_a_task_whose_worker_dies_is_retried(local_ray, tmp_path):
    from ray import cloudpickle

    cloudpickle.register_pickle_by_value(sys.modules[__name__])  # workers need not import tests
    try:
        tasks = [(str(tmp_path / f"m{k}"), k) for k in range(4)]
        assert sorted(local_ray.map_unordered(_die_once, tasks)) == [0, 1, 2, 3]
    finally:
        cloudpickle.unregister_pickle_by_value(sys.modules[__name__])


def test_killing_a_worker_mid_evaluation_loses_and_repeats_no_trace(local_ray, tmp_path):
    files = [bundled_scenarios()[n] for n in sorted(bundled_scenarios())]
    run = RunConfig(tuple(parse_agents("rulemove,gamebot")), 4, 0, 4.0, 1)
    tasks = plan(run, files, tmp_path / "out", with_reference=False)
    done = {}
    thread = threading.Thread(target=lambda: done.update(play(tasks, local_ray, progress=False)))
    thread.start()
    deadline = time.time() + 60
    while time.time() < deadline:  # kill a worker while it plays a group of rounds
        busy = subprocess.run(
            ["pgrep", "-f", "ray::_call"], capture_output=True, text=True
        ).stdout.split()
        if busy:
            os.kill(int(busy[0]), signal.SIGKILL)
            break
        time.sleep(0.2)
    else:
        pytest.fail("no Ray worker was seen playing")
    thread.join(timeout=300)
    assert (
        done["played"] == len(tasks) == 16
    )  # every round once: the dead worker's group was redone
    assert sorted(p.name for p in (tmp_path / "out").rglob("*.parquet")) == sorted(
        t.out.name for t in tasks
    )


def test_data_generate_on_ray_resumes_after_an_interrupt(tmp_path):
    out = tmp_path / "ds"
    mlmove = str(Path(sys.executable).parent / "mlmove")
    command = [mlmove, "data", "generate", "--rounds", "24", "--out", str(out),
               "--executor", "ray", "--workers", "2"]  # fmt: skip
    # Ctrl-C as a user presses it, even where this test runs as a background job (which
    # inherits SIGINT ignored, and so would its child)
    first = subprocess.Popen(
        command,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    seen = []
    reader = threading.Thread(target=lambda: seen.extend(iter(lambda: first.stderr.read(64), b"")))
    reader.start()
    deadline = time.time() + 180
    while time.time() < deadline:  # the progress bar says some rounds are in
        counts = [int(n) for n in re.findall(rb"(\d+)/24", b"".join(seen))]
        if counts and max(counts) >= 3:
            break
        time.sleep(0.2)
    first.send_signal(signal.SIGINT)
    first.wait(timeout=60)
    reader.join(timeout=10)
    assert first.returncode != 0  # interrupted, not finished
    stopped = {r["id"] for r in read_manifest(out)["rounds"]}
    assert 3 <= len(stopped) < 24  # what it had played was kept
    result = subprocess.run(command, capture_output=True, text=True, timeout=600)
    assert result.returncode == 0, result.stderr[-2000:]
    ids = [r["id"] for r in read_manifest(out)["rounds"]]
    assert sorted(ids) == sorted(f"0-{i}" for i in range(24)) and len(ids) == len(set(ids))
    assert stopped <= set(ids)
