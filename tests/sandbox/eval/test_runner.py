"""`mlmove eval` end to end on two short rounds, resuming, the executors, configurations."""

import json
import math
import shutil

import numpy as np
import pytest
import typer
from typer.testing import CliRunner

from sandbox.agents.learned import DEFAULT_CHECKPOINT
from sandbox.agents.system import AgentSystem
from sandbox.cli.eval import eval_command
from sandbox.eval.agents import EvalError, parse_agents
from sandbox.eval.executor import ProcessExecutor, SerialExecutor
from sandbox.eval.learned_rollout import LearnedRollout
from sandbox.eval.runner import (
    REFERENCE_AGENT,
    RoundTask,
    RunConfig,
    check_resume,
    play_group,
    play_round,
)
from sandbox.eval.scores import load_traces, resample
from sandbox.eval.trajectory import trajectory_errors
from simulator.scenario import bundled_scenarios, parse_scenario
from simulator.sim import Simulator
from simulator.trace import Trace

from .builders import make_trace

app = typer.Typer()
app.command("eval")(eval_command)
app.command("unused")(lambda: None)  # a second command keeps `eval` a named subcommand
LATENCY = {
    "ten_players": {k: 1.0 for k in ("median_ms", "iqr_ms", "p1_ms", "p10_ms", "p90_ms", "p99_ms")}
}


@pytest.fixture
def scenarios(tmp_path):
    folder = tmp_path / "scenarios"
    folder.mkdir()
    for path in bundled_scenarios().values():
        shutil.copy(path, folder)
    return folder


def _eval(scenarios, out, latency):
    result = CliRunner().invoke(
        app,
        [
            "eval",
            "--scenarios", str(scenarios),
            "--agents", "rulemove,gamebot",
            "--iterations", "1",
            "--workers", "1",
            "--out", str(out),
            "--max-seconds", "5.5",
            "--rollout-rounds", "2",
            "--latency", str(latency),
            "--no-progress",
        ],
    )  # fmt: skip
    assert result.exit_code == 0, result.output
    return json.loads(result.output.strip().splitlines()[-1])


def test_eval_plays_scores_reports_and_resumes(tmp_path, scenarios):
    latency = tmp_path / "latency.json"
    latency.write_text(json.dumps(LATENCY))
    out = tmp_path / "run"
    first = _eval(scenarios, out, latency)
    # 2 × (reference + 2 + the demonstrator with other seeds, the noise floor)
    assert first["play"]["played"] == 8 and first["play"]["skipped"] == 0
    traces = sorted(out.glob("traces/*/0/*.parquet"))
    labels = [p.relative_to(out).parts[1] for p in traces]
    assert labels == ["demonstrator"] * 2 + ["gamebot"] * 2 + ["rulemove"] * 2
    assert len(list((out / "reference").glob("*.parquet"))) == 2
    metrics = json.loads((out / "metrics.json").read_text())
    assert set(metrics["configurations"]) == {"rulemove", "gamebot", "demonstrator"}
    floor = metrics["noise_floor"]
    assert floor["label"] == "demonstrator"
    assert floor["ratios"]["demonstrator"]["occupancy_emd"] == pytest.approx(1.0)
    emds = {
        k: c["summary"]["occupancy_emd"]["median"] for k, c in metrics["configurations"].items()
    }
    ratio = floor["ratios"]["gamebot"]["occupancy_emd"]
    assert ratio == pytest.approx(emds["gamebot"] / emds["demonstrator"])
    assert "Fidelity" in (out / "report.html").read_text()
    emd = metrics["configurations"]["rulemove"]["summary"]["occupancy_emd"]
    assert emd["n"] == 1 and emd["median"] > 0
    assert len(metrics["configurations"]["gamebot"]["entries"]["spread_error"]) == 6
    assert metrics["trajectory"]["ground_truth"]["windows"] >= 1  # 5 s windows
    assert metrics["latency"] == LATENCY
    assert (out / "report.html").is_file() and (out / "occupancy.png").is_file()

    stamps = {p: p.stat().st_mtime_ns for p in traces}
    again = _eval(scenarios, out, latency)
    assert again["play"]["played"] == 0 and again["play"]["skipped"] == 8
    assert {p: p.stat().st_mtime_ns for p in traces} == stamps


def test_resume_refuses_a_different_run(tmp_path):
    agents = tuple(parse_agents("rulemove"))
    check_resume(RunConfig(agents, seed=0), tmp_path)
    check_resume(RunConfig((*agents, *parse_agents("gamebot")), seed=0), tmp_path)  # adds
    with pytest.raises(EvalError, match="seed=0"):
        check_resume(RunConfig(agents, seed=1), tmp_path)
    with pytest.raises(EvalError, match="label 'rulemove'"):
        check_resume(RunConfig(tuple(parse_agents("rulemove=gamebot")), seed=0), tmp_path)


def test_agents_parse_labels_checkpoints_and_errors(tmp_path):
    ckpt = tmp_path / "noattn.pt"
    ckpt.write_bytes(b"")
    configs = parse_agents(f"mlmove, rulemove, mlmove@{ckpt}, abl=mlmove@{ckpt}")
    assert [c.label for c in configs] == ["mlmove", "rulemove", "mlmove-noattn", "abl"]
    assert configs[2].source_options() == {"mlmove": {"checkpoint": ckpt}}
    assert configs[1].source_options() == {}
    for text, message in (
        ("rulemove,humans", "allowed: .*gamebot"),
        ("rulemove,rulemove", "repeat"),
        (f"gamebot@{ckpt}", "only mlmove takes a checkpoint"),
        (f"mlmove@{tmp_path / 'missing.pt'}", "is not a file"),
        ("reference=rulemove", "bad label"),
        ("", "no configuration"),
        ("rulemove?temperature=0.5", "only mlmove takes sampling options"),
        ("mlmove?temperature=0", "temperature must be a positive number"),
        ("mlmove?temperature=1&temperature=x", "temperature must be a positive number"),
        ("mlmove?heat=2", "unknown option 'heat'; allowed: temperature, hold, endgame_temp"),
        ("mlmove?hold=0.5", "hold must be a number of decisions, at least 1"),
        ("mlmove?endgame_temperature=-1", "endgame_temperature must be a positive number"),
        ("mlmove?stature_hold=0", "stature_hold must be a number of moving decisions"),
        ("mlmove?move_hold=0.5", "move_hold must be a number of decisions, at least 1"),
        ("mlmove?prior_scale=0", "prior_scale must be a positive number"),
    ):
        with pytest.raises(EvalError, match=message):
            parse_agents(text)


def test_sampling_options_reach_the_learned_policy(dust2):
    (cold,) = parse_agents("mlmove?temperature=0.5")
    assert cold.label == "mlmove-t0.5" and cold.spec == "mlmove-t0.5=mlmove?temperature=0.5"
    obs = Simulator(dust2).reset(parse_scenario(bundled_scenarios()["a_three_way_retake"]))
    agents = AgentSystem(dust2, default_source="mlmove", source_options=cold.source_options())
    agents.reset(obs)
    assert {p.model.temperature for p in agents.instances.values()} == {0.5}
    (held,) = parse_agents("mlmove?hold=8&temperature=0.7")
    assert held.label == "mlmove-t0.7-h8"
    assert held.spec == "mlmove-t0.7-h8=mlmove?temperature=0.7&hold=8"
    agents = AgentSystem(dust2, default_source="mlmove", source_options=held.source_options())
    agents.reset(obs)
    assert {(p.model.temperature, p.hold) for p in agents.instances.values()} == {(0.7, 8.0)}
    (endgame,) = parse_agents("mlmove?endgame_temperature=0.75")
    assert endgame.spec == "mlmove-e0.75=mlmove?endgame_temperature=0.75"
    agents = AgentSystem(dust2, default_source="mlmove", source_options=endgame.source_options())
    agents.reset(obs)
    models = {p.model for p in agents.instances.values()}
    assert {(m.temperature, m.endgame_temperature) for m in models} == {(1.0, 0.75)}
    (kept,) = parse_agents("mlmove?move_hold=8&stature_hold=1000")
    assert kept.spec == "mlmove-s1000-m8=mlmove?stature_hold=1000&move_hold=8"
    agents = AgentSystem(dust2, default_source="mlmove", source_options=kept.source_options())
    agents.reset(obs)
    assert {(p.stature_hold, p.move_hold) for p in agents.instances.values()} == {(1000.0, 8.0)}
    (scaled,) = parse_agents("mlmove?prior_scale=2")
    assert scaled.spec == "mlmove-p2=mlmove?prior_scale=2"
    assert scaled.source_options() == {"mlmove": {"prior_scale": 2.0}}


def test_executors_run_every_task_and_raise_task_errors():
    tasks = [1.0, 4.0, 9.0]
    for executor in (SerialExecutor(), ProcessExecutor(2)):
        assert sorted(executor.map_unordered(math.sqrt, tasks)) == [1.0, 2.0, 3.0]
    with pytest.raises(ValueError, match="math domain"):
        list(SerialExecutor().map_unordered(math.sqrt, [-1.0]))
    with pytest.raises(ValueError, match="at least 1"):
        ProcessExecutor(0)


def test_resample_keeps_every_eighth_tick_and_maps_event_ticks():
    t = 33
    trace = make_trace(
        np.zeros((t, 10, 3)),
        np.ones((t, 10)),
        events=[{"kind": "elimination", "tick": 17, "source": "CT0", "target": "T0"}],
        result={"winner": "CT", "reason": "bomb_defused", "end_tick": 31},
    )
    slow = resample(trace, 16)
    assert slow.n_ticks == 5 and slow.meta["tick_rate"] == 16
    assert slow.events[0]["tick"] == 2 and slow.result["end_tick"] == 3
    assert resample(slow, 16) is slow


def test_a_resampled_trace_saves_and_loads(tmp_path):
    trace = make_trace(np.zeros((33, 10, 3)), np.ones((33, 10)))
    resample(trace, 16).save(tmp_path / "slow.parquet")
    assert Trace.load(tmp_path / "slow.parquet").n_ticks == 5


def test_the_learned_model_rolls_out_from_a_logged_round(tmp_path, dust2):
    scenario = bundled_scenarios()["a_three_way_retake"]
    out = tmp_path / "round.parquet"
    play_round(RoundTask(REFERENCE_AGENT, None, scenario, 3, out, 6 * 128, 1))
    (trace,) = load_traces([out])
    policy = LearnedRollout(dust2, DEFAULT_CHECKPOINT)
    errors = trajectory_errors([trace], policy, k=2)
    assert errors.shape == (1, 2) and np.isfinite(errors).all() and (errors > 0).all()


def test_lockstep_games_batch_the_model_and_play_as_alone(tmp_path):
    """Rounds stepped together with one model call per decision equal rounds played alone."""
    (mlmove,) = parse_agents("mlmove")
    scenario = bundled_scenarios()["a_three_way_retake"]

    def task(seed, folder):
        return RoundTask(mlmove, 0, scenario, seed, tmp_path / folder / f"{seed}.parquet", 384, 1)

    together = play_group([task(s, "group") for s in (1, 2, 3)])
    alone = [play_round(task(s, "alone")) for s in (1, 2, 3)]
    assert [i.ticks for i in together] == [i.ticks for i in alone]
    for s in (1, 2, 3):
        a, b = (load_traces([tmp_path / f / f"{s}.parquet"])[0] for f in ("group", "alone"))
        np.testing.assert_allclose(a.pf, b.pf, atol=1e-3)


def test_a_history_model_rolls_out_too(tmp_path, dust2):
    from model.config import ModelConfig
    from tests.checkpoint_helpers import random_checkpoint

    out = tmp_path / "round.parquet"
    scenario = bundled_scenarios()["a_three_way_retake"]
    play_round(RoundTask(REFERENCE_AGENT, None, scenario, 3, out, 6 * 128, 1))
    for flags in (False, True):  # a state-flag model reads the logged flags
        config = ModelConfig(layers=1, width=32, feed_forward=64, history=True, state_flags=flags)
        path = random_checkpoint(tmp_path / f"h{flags}.pt", config)
        errors = trajectory_errors(load_traces([out]), LearnedRollout(dust2, path), k=2)
        assert errors.shape == (1, 2) and np.isfinite(errors).all()


def test_the_noise_floor_is_the_listed_demonstrator_or_an_added_one():
    from sandbox.eval.agents import NOISE_FLOOR, with_noise_floor

    configs, floor = with_noise_floor(parse_agents("mlmove,gamebot"))
    assert floor == NOISE_FLOOR and configs[-1] == NOISE_FLOOR and len(configs) == 3
    configs, floor = with_noise_floor(parse_agents("teacher=demonstrator,gamebot"))
    assert floor.label == "teacher" and len(configs) == 2
    with pytest.raises(EvalError, match="'demonstrator' is kept for the noise floor"):
        with_noise_floor(parse_agents("demonstrator=gamebot"))


def test_an_unknown_executor_or_a_stray_address_is_a_one_line_error(tmp_path, scenarios):
    base = ["eval", "--scenarios", str(scenarios), "--out", str(tmp_path / "o"), "--no-progress"]
    for extra, words in (
        (["--executor", "slurm"], "--executor must be local or ray"),
        (["--address", "head:6379"], "--address needs --executor ray"),
    ):
        result = CliRunner().invoke(app, [*base, *extra])
        assert result.exit_code == 2 and words in result.stderr
    assert not (tmp_path / "o" / "traces").exists()
