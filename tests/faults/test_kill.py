"""kill -9 of every long-running command, then the same command again: it lists, resumes or
refuses cleanly, leaves no truncated file, and loses nothing it had acknowledged.

Each command runs as its own process (the installed `mlmove`), killed with SIGKILL at a point
it really reached (a shard, an epoch, a round, a clip saved) and never after it finished."""

import contextlib
import json
import os
import signal
import socket
import subprocess
import sys
import threading
import time
import urllib.error
import urllib.request
from pathlib import Path

import numpy as np
import pytest
import torch

from model.data.store import check_shards, load_shard, read_manifest
from simulator.scenario import BUNDLED_DIR

pytestmark = pytest.mark.slow
MLMOVE = str(Path(sys.executable).parent / "mlmove")
# `mlmove data generate` with shards of a round or two, so a kill lands between flushes
SMALL_SHARDS = (
    "import sys, model.data.store as s; s.SHARD_SAMPLES = 200; "
    "from sandbox.cli import app; sys.argv[0] = 'mlmove'; app()"
)


def killed_when(args: list[str], reached, env=None, timeout: float = 120.0) -> None:
    """Run a command until reached() holds, then SIGKILL it; fails if it ended before."""
    proc = subprocess.Popen(
        args, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, start_new_session=True
    )
    deadline = time.monotonic() + timeout
    while not reached():
        assert proc.poll() is None, f"ended before the kill: {proc.stderr.read().decode()[-500:]}"
        assert time.monotonic() < deadline, "never reached the point to kill at"
        time.sleep(0.05)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()


def finished(args: list[str], env=None) -> None:
    result = subprocess.run(args, env=env, capture_output=True, text=True, timeout=600)
    assert result.returncode == 0, result.stderr[-2000:]


# --- data generate ----------------------------------------------------------------------------
def generate(out: Path) -> list[str]:
    return [sys.executable, "-c", SMALL_SHARDS, "data", "generate", "--rounds", "8", "--out",
            str(out)]  # fmt: skip


def shards_of(folder: Path) -> int:
    try:
        return len(read_manifest(folder)["shards"])
    except Exception:  # noqa: BLE001 - not written yet
        return 0


@pytest.fixture(scope="module")
def dataset(tmp_path_factory) -> Path:
    """An uninterrupted `data generate` run (also what train and the comparison read)."""
    out = tmp_path_factory.mktemp("whole") / "ds"
    finished(generate(out))
    return out


def test_data_generate_resumes_after_kill_to_the_same_dataset(dataset, tmp_path):
    out = tmp_path / "ds"
    killed_when(generate(out), lambda: shards_of(out) >= 2)
    check_shards(out)  # what is there is whole
    kept = {r["id"] for r in read_manifest(out)["rounds"]}
    finished(generate(out))
    again, whole = read_manifest(out), read_manifest(dataset)
    assert kept <= {r["id"] for r in again["rounds"]}  # nothing written was lost
    assert again["rounds"] == whole["rounds"] and again["counts"] == whole["counts"]
    for a, b in zip(again["shards"], whole["shards"], strict=True):
        x, y = load_shard(out / a["file"]), load_shard(dataset / b["file"])
        assert all(np.array_equal(x[k], y[k]) for k in x)


# --- model train ------------------------------------------------------------------------------
def train(dataset: Path, out: Path) -> list[str]:
    return [MLMOVE, "model", "train", str(dataset), "--out", str(out), "--layers", "1",
            "--width", "16", "--heads", "2", "--feed-forward", "32", "--epochs", "4",
            "--batch-size", "4", "--warmup-steps", "10", "--max-batches", "60"]  # fmt: skip


def epochs_done(run: Path) -> int:
    try:
        return len((run / "metrics.csv").read_text().splitlines()) - 1
    except FileNotFoundError:
        return 0


def test_train_resumes_after_kill_to_the_same_weights(dataset, tmp_path):
    killed_when(train(dataset, tmp_path / "killed"), lambda: epochs_done(tmp_path / "killed") >= 1)
    finished(train(dataset, tmp_path / "killed"))
    finished(train(dataset, tmp_path / "whole"))
    a = torch.load(tmp_path / "killed" / "last.pt", weights_only=False)
    b = torch.load(tmp_path / "whole" / "last.pt", weights_only=False)
    assert len(a["metrics"]) == len(b["metrics"]) == 4
    assert all(torch.equal(a["model"][k], b["model"][k]) for k in b["model"])


# --- eval -------------------------------------------------------------------------------------
def evaluate(out: Path) -> list[str]:
    return [MLMOVE, "eval", "--scenarios", str(BUNDLED_DIR), "--agents", "rulemove",
            "--iterations", "3", "--workers", "1", "--max-seconds", "5", "--rollout-rounds",
            "0", "--no-progress", "--out", str(out)]  # fmt: skip


def test_eval_resumes_after_kill_to_the_same_metrics(tmp_path):
    out = tmp_path / "killed"
    killed_when(evaluate(out), lambda: len(list(out.glob("traces/*/*/*.parquet"))) >= 3)
    finished(evaluate(out))
    finished(evaluate(tmp_path / "whole"))
    a, b = (json.loads((p / "metrics.json").read_text()) for p in (out, tmp_path / "whole"))
    assert a["play"]["skipped"] >= 3  # the rounds played before the kill were kept
    for key in ("configurations", "reference", "noise_floor", "trajectory"):
        assert a[key] == b[key], key


# --- serve ------------------------------------------------------------------------------------
class Service:
    """`mlmove serve` on a free port with its data folder in a temporary directory."""

    def __init__(self, data: Path):
        with socket.socket() as s:
            s.bind(("127.0.0.1", 0))
            self.port = s.getsockname()[1]
        self.env = {**os.environ, "MLMOVE_DATA": str(data)}
        self.base = f"http://127.0.0.1:{self.port}"
        self.proc = None

    def start(self) -> "Service":
        self.proc = subprocess.Popen(
            [MLMOVE, "serve", "--port", str(self.port)],
            env=self.env,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
        )
        deadline = time.monotonic() + 60
        while True:
            try:
                self.call("GET", "/api/scenarios")
                return self
            except (urllib.error.URLError, ConnectionError):
                assert self.proc.poll() is None and time.monotonic() < deadline
                time.sleep(0.2)

    def kill(self) -> None:
        self.proc.send_signal(signal.SIGKILL)
        self.proc.wait()

    def call(self, method: str, path: str, body=None):
        data = None if body is None else json.dumps(body).encode()
        req = urllib.request.Request(
            self.base + path, data, {"Content-Type": "application/json"}, method=method
        )
        with urllib.request.urlopen(req, timeout=30) as r:
            return json.loads(r.read() or b"null")


def whole_clip(folder: Path) -> bool:
    meta = json.loads((folder / "meta.json").read_text())
    files = ("trace.parquet", "clip.viser", "clip.html")
    return meta["id"] == folder.name and all((folder / f).stat().st_size > 0 for f in files)


def test_serve_killed_while_recording_and_saving_keeps_what_it_acknowledged(tmp_path):
    data = tmp_path / "data"
    service = Service(data).start()
    try:
        start = {"random": {"offense": 2, "defense": 1}, "default_source": "rulemove"}
        sid = service.call("POST", "/api/sessions", start)["id"]
        service.call("POST", f"/api/sessions/{sid}/scenario", {"name": "kept"})
        service.call("POST", f"/api/sessions/{sid}/recording", {"max_seconds": 30})
        time.sleep(1.0)
        kept = service.call("DELETE", f"/api/sessions/{sid}/recording")["id"]
        service.call("POST", f"/api/sessions/{sid}/recording", {"max_seconds": 30})
        time.sleep(0.5)
        service.kill()  # while recording

        for delay in (0.0, 0.01, 0.05, 0.2):  # while saving: the stop request in flight
            service.start()
            sid = service.call("POST", "/api/sessions", start)["id"]
            service.call("POST", f"/api/sessions/{sid}/recording", {"max_seconds": 30})
            time.sleep(1.0)
            stop = threading.Thread(
                target=lambda s=sid: _ignore_errors(
                    service.call, "DELETE", f"/api/sessions/{s}/recording"
                )
            )
            stop.start()
            time.sleep(delay)
            service.kill()
            stop.join()

        service.start()
        listed = service.call("GET", f"/api/clips?ids={kept}")
        assert [c["id"] for c in listed] == [kept]
        with urllib.request.urlopen(f"{service.base}/api/clips/{kept}/clip.html") as r:
            assert b"<html" in r.read(200).lower()
        assert "kept" in service.call("GET", "/api/scenarios")["saved"]
        json.loads((data / "scenarios" / "kept.json").read_text())  # whole
        clips = data / "clips"
        assert not list(clips.glob(".*.tmp"))  # cleaned at start
        assert all(whole_clip(folder) for folder in clips.iterdir())
    finally:
        if service.proc.poll() is None:
            service.kill()


def _ignore_errors(fn, *args) -> None:
    with contextlib.suppress(urllib.error.URLError, ConnectionError, OSError):
        fn(*args)  # the service is killed under the request
