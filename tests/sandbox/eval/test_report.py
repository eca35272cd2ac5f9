"""The report from a tiny run: tables beside the dissertation's numbers, and real figures."""

import numpy as np
from PIL import Image

from sandbox.eval import report, runner, scores
from sandbox.eval.agents import parse_agents
from sandbox.eval.executor import SerialExecutor
from simulator.files import write_json
from simulator.scenario import bundled_scenarios

FIGURES = ("occupancy", "kills", "lifetimes", "shots_per_kill", "teamwork")


def test_report_builds_from_a_tiny_run(tmp_path):
    agents = parse_agents("rulemove,gamebot")
    run = runner.RunConfig(tuple(agents), iterations=2, max_seconds=3.0)
    files = sorted(bundled_scenarios().values())
    tasks = runner.plan(run, files, tmp_path, with_reference=True)
    played = runner.play(tasks, SerialExecutor(), progress=False)
    assert played["played"] == len(tasks) == 2 * (1 + 2 * 2)
    runs = {
        a.label: [[t.out for t in tasks if t.agent == a and t.iteration == i] for i in range(2)]
        for a in agents
    }
    reference = [t.out for t in tasks if t.iteration is None]
    summary = scores.score(
        tmp_path, agents, runs, reference, SerialExecutor(), rollout_rounds=0, progress=False
    )
    assert summary["configurations"]["gamebot"]["summary"]["occupancy_emd"]["n"] == 2
    standing = [e["median"] for e in summary["reference"]["entries"]["still_share"]]
    assert len(standing) == 2 and all(0.0 < s < 1.0 for s in standing)  # CT, T of the reference
    summary.update(
        scenarios=len(files),
        iterations=2,
        reference_source="demonstrator rounds (generated)",
        play=played,
        latency={},
        load_average=[1.0, 1.0, 1.0],
    )
    write_json(tmp_path / "metrics.json", summary)

    page = report.build_report(tmp_path).read_text()
    for text in (
        "Table 7.1",
        "Table 7.2",
        "paper 14.7 ± 1.7",
        "paper 87",
        "not measured",
        "Movement",
        "Occupancy by side, bombsite and phase",
        "all: CT",
        "Bombsite balance",
        "CT time in A rounds %",
    ):
        assert text in page
    assert "Table 7.6" not in page  # no rollouts asked for
    for name in FIGURES:
        assert f'src="{name}.png"' in page
        image = np.asarray(Image.open(tmp_path / f"{name}.png").convert("L"))
        assert image.std() > 5  # something was drawn


def test_ablations_meet_the_dissertations_numbers_by_their_flags():
    learned = {"source": "mlmove", "model": {"no_attention": False, "history": False}}
    assert report.paper_name(learned) == "MLMove"
    assert report.paper_name({**learned, "model": {"no_attention": True}}) == "no attention"
    assert report.paper_name({**learned, "model": {"history": True}}) == "with history"
    assert report.paper_name({"source": "gamebot", "model": None}) == "GameBot"
    assert report.paper_name({"source": "demonstrator", "model": None}) is None


def test_the_site_table_gives_each_cell_as_a_multiple_of_the_noise_floor():
    def config(*medians):
        entries = [{"median": m, "iqr": 0.0, "n": 1} for m in medians]
        summary = {name: entries[0] for name in scores.FIDELITY_METRICS}
        sides = [{"median": 4.0 * m, "iqr": 0.0, "n": 1} for m in medians[:2]]
        return {
            "summary": summary,
            "entries": {"side_occupancy_emd": sides, "site_occupancy_emd": entries},
        }

    metrics = {
        "configurations": {
            "mlmove": config(2.0, 3.0, 1.5, None),
            "floor": config(1.0, 2.0, 0.0, 1.0),
        }
    }
    metrics["noise_floor"] = scores.noise_floor_ratios(metrics, "floor")
    ratios = metrics["noise_floor"]["ratios"]["mlmove"]
    assert ratios["site_occupancy_emd"] == [2.0, 1.5, None, None]
    assert ratios["side_occupancy_emd"] == [2.0, 1.5]
    page = report.site_table(metrics)
    assert "<th>all: CT</th><th>all: T</th><th>A: CT</th>" in page
    assert "8.00 ± 0.00 (2.00×)" in page and "12.00 ± 0.00 (1.50×)" in page  # all rounds
    assert "2.00 ± 0.00 (2.00×)" in page and "3.00 ± 0.00 (1.50×)" in page
    assert "1.50 ± 0.00<" in page  # a floor of 0 gives no multiple
    assert "<td>–</td>" in page  # nothing defined at that site
    for c in metrics["configurations"].values():  # scored before the per-side split existed
        del c["entries"]["side_occupancy_emd"]
    older = report.site_table(metrics)
    assert "all: CT" not in older and "<th>A: CT</th>" in older
    assert report.site_table({"configurations": {"old": {"entries": {}}}}) == ""
    assert "phase_occupancy_emd" not in ratios  # scored before the phase split existed
