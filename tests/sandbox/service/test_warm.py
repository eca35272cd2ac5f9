"""The service compiles the game's kernels before it accepts anyone (warm.py): in a fresh
process, once the app has started, a session's tick finds them compiled."""

import subprocess
import sys

STARTED_APP = """
import tempfile
from pathlib import Path
from fastapi.testclient import TestClient
from sandbox.service.app import ServiceConfig, create_app
from simulator.kernel import step_games
from sandbox.agents._areas import grow_possible
tmp = Path(tempfile.mkdtemp())
app = create_app(ServiceConfig(clips_dir=tmp / "c", scenarios_dir=tmp / "s"))
print(len(step_games.signatures), len(grow_possible.signatures))
with TestClient(app):
    print(len(step_games.signatures), len(grow_possible.signatures))
"""


def test_the_kernels_are_compiled_before_the_service_answers():
    out = subprocess.run(
        [sys.executable, "-c", STARTED_APP], capture_output=True, text=True, timeout=300
    )
    assert out.returncode == 0, out.stderr
    before, after = (line.split() for line in out.stdout.split("\n")[:2])
    assert before == ["0", "0"]  # nothing compiled just by creating the app
    assert "0" not in after
