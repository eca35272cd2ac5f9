"""CAT-K rounds: the model replays the demonstrator's round from the same start, pulled along
its path (closest among the top-K classes) and labelled toward it; one iteration end to end
on a tiny model."""

import json

import numpy as np
import pytest
import torch
from typer.testing import CliRunner

from model.config import ModelConfig
from model.data.labels import MISSING, trace_classes
from model.data.store import iterate_batches, read_manifest
from model.movement import N_CLASSES, RUN, STAND_STILL, WALK, encode
from sandbox.cli import app
from sandbox.data.catk import WISH_DIRECTION, WISH_FACTOR, CatkMove, play_round, predicted_positions
from sandbox.data.generate import play_round as teacher_round
from simulator import physics
from simulator.constants import ACCELERATE, DT
from simulator.scenario import RetakesConfig
from tests.checkpoint_helpers import random_checkpoint

TINY = ModelConfig(layers=1, width=16, feed_forward=16)
START = RetakesConfig(offense=2, defense=1, bombsite="A")
STYLES = ("default", "default")


@pytest.fixture(scope="module")
def tiny_checkpoint(tmp_path_factory):
    torch.manual_seed(0)
    return random_checkpoint(tmp_path_factory.mktemp("tiny") / "tiny.pt", TINY)


def _ground_moves(velocity, cls: int, max_speed: float, ticks: int) -> np.ndarray:
    """Where the simulator's own friction and acceleration put a player holding cls."""
    vx, vy = velocity
    (wx, wy), factor = WISH_DIRECTION[cls], WISH_FACTOR[cls]
    moved = np.zeros(2)
    for _ in range(ticks):
        vx, vy = physics._friction(vx, vy)
        if factor:
            vx, vy = physics._accelerate(vx, vy, wx, wy, factor * max_speed, ACCELERATE, max_speed)
        moved += np.array([vx, vy]) * DT
    return moved


@pytest.mark.parametrize("velocity", [(0.0, 0.0), (220.0, 0.0), (-90.0, 150.0)])
def test_predicted_positions_are_the_simulators_ground_movement(velocity):
    position = np.array([100.0, -50.0, 3.0])
    predicted = predicted_positions(position, np.array([*velocity, 0.0]), 225.0, 16)
    assert predicted.shape == (N_CLASSES, 2)
    for cls in (STAND_STILL, encode(0), encode(4, 1), encode(11, 2), encode(7, 0, True)):
        expected = position[:2] + _ground_moves(velocity, cls, 225.0, 16)
        assert np.allclose(predicted[cls], expected, atol=1e-6)


def _gaps(sim, mover, teacher):
    """(decision gaps in units between the player and its teacher counterpart, both alive;
    agreement of the labels with the teacher's own class where labelled)."""
    student = sim.trace()
    classes = trace_classes(teacher)
    gaps, agree = [], []
    for tick, labels in sorted(mover.decisions.items()):
        if tick >= teacher.n_ticks - mover.ahead:
            break
        both = student.alive[tick] & teacher.alive[tick]
        gap = np.hypot(*(student.positions[tick, :, :2] - teacher.positions[tick, :, :2]).T)
        gaps.extend(gap[both])
        labelled = labels != MISSING
        agree.extend(labels[labelled] == classes[tick + mover.ahead, labelled])
    return np.array(gaps), np.array(agree)


def test_the_model_is_pulled_along_the_teachers_path_and_labelled_toward_it(tiny_checkpoint):
    teacher = teacher_round("c-0", START, STYLES)[0].trace()
    sim, pulled = play_round("c-0", START, STYLES, tiny_checkpoint, top_k=N_CLASSES)
    gaps, agree = _gaps(sim, pulled, teacher)
    # on the teacher's path (median 12 units here, the free model's 934): its classes
    assert np.median(gaps) < 15 and agree.mean() > 0.7
    sim, free = play_round("c-0", START, STYLES, tiny_checkpoint, top_k=1)
    free_gaps, _ = _gaps(sim, free, teacher)
    assert np.median(free_gaps) > 5 * np.median(gaps)  # the random model alone goes elsewhere
    # labels stop where the teacher's player is dead or too far away
    student = sim.trace()
    for tick, labels in free.decisions.items():
        gone = ~teacher.alive[min(tick + free.ahead, teacher.n_ticks - 1)]
        assert (labels[gone & student.alive[tick]] == MISSING).all()


def test_top_k_must_name_some_classes():
    with pytest.raises(ValueError, match="top_k must lie in 1..97, got 0"):
        CatkMove(None, None, 0, np.random.default_rng(0))


def test_a_catk_iteration_runs_end_to_end(tmp_path, tiny_checkpoint):
    runner = CliRunner()
    bc, catk = tmp_path / "bc", tmp_path / "catk"
    result = runner.invoke(app, ["data", "generate", "--rounds", "2", "--out", str(bc)])
    assert result.exit_code == 0, result.output
    result = runner.invoke(
        app,
        ["data", "catk", "--checkpoint", str(tiny_checkpoint), "--rounds", "2"]
        + ["--out", str(catk), "--top-k", "5", "--seed", "5"],
    )
    assert result.exit_code == 0, result.output
    rounds = read_manifest(catk)["rounds"]
    assert [r["id"] for r in rounds] == ["5-0", "5-1"]
    assert {r["top_k"] for r in rounds} == {5} and all("CAT-K" in r["labels"] for r in rounds)
    batch = next(iterate_batches(catk, "train", 4096))
    assert (batch["labels"] >= 0).sum() > 100
    result = runner.invoke(
        app,
        ["model", "train", str(bc), str(catk), "--out", str(tmp_path / "run")]
        + ["--init", str(tiny_checkpoint), "--epochs", "1", "--batch-size", "256"],
    )
    assert result.exit_code == 0, result.output
    assert json.loads((tmp_path / "run" / "run.json").read_text())["datasets"][1] == str(catk)
    result = runner.invoke(
        app, ["data", "catk", "--checkpoint", str(tmp_path / "none.pt")]
        + ["--rounds", "1", "--out", str(tmp_path / "x")],
    )  # fmt: skip
    assert result.exit_code == 2 and "not a loadable checkpoint" in result.output


def test_labels_keep_the_teachers_stature():
    error = np.full(N_CLASSES, 50.0)
    error[encode(0, RUN)], error[encode(1, WALK)], error[encode(0, WALK)] = 1.0, 20.0, 30.0
    # a lagging player catches up fastest running, but the teacher walked: walk toward it
    assert CatkMove._label(error, encode(0, WALK)) == encode(1, WALK)
    error[encode(0, WALK)] = 25.0  # within KEEP_TEACHER of the best walk: the teacher's own
    assert CatkMove._label(error, encode(0, WALK)) == encode(0, WALK)
    assert CatkMove._label(error, STAND_STILL) == encode(0, RUN)  # it stood: any stature
