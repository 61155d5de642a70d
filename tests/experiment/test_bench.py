"""Bench tables, plots and OMPL benchmark logs (read back by OMPL's own ompl_benchmark_statistics.py)."""

import csv
import importlib.util
import json
import math
import sqlite3
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from graspplan.experiment.bench import (
    COLUMNS,
    OMPL_PLANNER_NAMES,
    STATS_COLUMNS,
    STATUS_ENUM,
    BenchCase,
    BenchOutcome,
    BenchRun,
    bench_cases,
    physics_columns,
    run_bench,
    summarize,
    write_bench_outputs,
)
from graspplan.experiment.config import ExperimentConfig

NAN = float("nan")


def run(planner, seed, time_s, solved, epsilon=NAN, physics="", **columns):
    physics_fields = {**physics_columns(None), "physics": physics, "physics_reason": "held" if physics == "held" else "",
                      **columns}
    return BenchRun(planner=planner, scene="box_on_table", robot="panda_barrett", seed=seed,
                    status="solved" if solved else "timeout", solved=solved, planning_time_s=time_s,
                    path_length=1.5 if solved else NAN, trajectory_s=3.0 if solved else NAN,
                    epsilon=epsilon, score=0.5 if solved else NAN, tree_size=10 + seed, collision_checks=100,
                    grasp_hypotheses=3, grasps_evaluated=2, iterations=20, **physics_fields,
                    message="" if solved else "no grasp")


RUNS = (
    run("grasp_rrt", 0, 0.1, True, 0.05, "held"),
    run("grasp_rrt", 1, 0.2, True, 0.03, "failed"),
    run("grasp_rrt", 2, 5.0, False),
    run("ranked_rrtconnect", 0, 0.4, True, 0.08),
    run("ranked_rrtconnect", 1, 0.6, True, 0.02),
    run("ranked_rrtconnect", 2, 0.5, True, 0.04),
)


def test_summary_worked_example():
    summary = summarize(RUNS)
    grrt = summary["grasp_rrt"]["box_on_table/panda_barrett"]
    assert grrt["runs"] == 3 and grrt["success_rate"] == pytest.approx(2 / 3)
    assert grrt["median_s"] == pytest.approx(0.2)
    assert grrt["p90_s"] == pytest.approx(0.2 + 0.8 * (5.0 - 0.2))  # linear interpolation at rank 1.8
    assert grrt["quality"] == pytest.approx(0.04)  # median epsilon of the solved runs only
    assert grrt["physics_success_rate"] == pytest.approx(0.5)
    ranked = summary["ranked_rrtconnect"]["box_on_table/panda_barrett"]
    assert ranked["success_rate"] == 1.0 and ranked["physics_success_rate"] is None
    assert ranked["robust_hold_rate"] is None and ranked["engine_agreement"] is None
    assert ranked["median_s"] == pytest.approx(0.5)


def test_physics_summary_worked_example():
    runs = (
        run("grasp_rrt", 0, 0.1, True, physics="held", lift_hold="held", gravity_6dir="held", shake="failed",
            transport="not_run", robust_hold_rate=0.75, compare_physics="held"),
        run("grasp_rrt", 1, 0.1, True, physics="failed", lift_hold="held", gravity_6dir="failed", shake="held",
            transport="held", robust_hold_rate=0.25, compare_physics="held"),
        run("grasp_rrt", 2, 0.1, True, physics="failed", robust_hold_rate=0.0, compare_physics="failed"),
        run("grasp_rrt", 3, 0.1, False),
    )
    s = summarize(runs)["grasp_rrt"]["box_on_table/panda_barrett"]
    assert s["physics_success_rate"] == pytest.approx(1 / 3)
    assert s["robust_hold_rate"] == pytest.approx((0.75 + 0.25 + 0.0) / 3)
    # each test over the runs that reached it (run 2 failed before any hold test)
    assert s["test_hold_rates"] == {"lift_hold": 1.0, "gravity_6dir": 0.5, "shake": 0.5, "transport": 0.5}
    assert s["engine_agreement"] == pytest.approx(2 / 3)  # run 1: held in one engine, failed in the other


@pytest.fixture(scope="module")
def written(tmp_path_factory):
    out = tmp_path_factory.mktemp("bench")
    paths = write_bench_outputs(BenchOutcome(RUNS, 12.5, 5.0), out, setup="test sweep")
    return out, paths


def test_results_csv_reads_back_and_plots_are_png(written):
    out, paths = written
    rows = list(csv.DictReader((out / "results.csv").open()))
    assert tuple(rows[0]) == COLUMNS and len(rows) == len(RUNS)
    for row, r in zip(rows, RUNS):
        assert (row["planner"], int(row["seed"]), float(row["planning_time_s"]), row["solved"]) == (
            r.planner, r.seed, r.planning_time_s, str(r.solved))
    summary = json.loads((out / "summary.json").read_text())
    assert summary["runs"] == 6 and summary["planners"] == json.loads(json.dumps(summarize(RUNS)))
    for name in ("success_rate.png", "planning_time.png", "grasp_quality.png"):
        data = (out / name).read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 5000
    assert not list(out.rglob("*.tmp"))


def test_a_sweep_without_runs_writes_its_table_and_summary_and_no_plots(tmp_path):
    """No feasible generated scene leaves no run: the outputs say so instead of failing on the plots
    (experiments/bench_generated.py --quick --split development raised ZeroDivisionError there)."""
    paths = write_bench_outputs(BenchOutcome((), 3.0, 5.0), tmp_path, setup="test sweep")
    rows = list(csv.DictReader((tmp_path / "results.csv").open()))
    assert rows == [] and (tmp_path / "results.csv").read_text().startswith(",".join(COLUMNS[:2]))
    assert json.loads((tmp_path / "summary.json").read_text())["runs"] == 0
    assert not list(tmp_path.glob("*.png")) and all(p.is_file() for p in paths)


def test_ompl_log_becomes_a_planner_arena_database_with_ompls_own_script(written, tmp_path):
    out, _ = written
    log = out / "ompl" / "box_on_table_panda_barrett.log"
    script = Path(importlib.util.find_spec("ompl").origin).parent / "ompl_benchmark_statistics.py"
    assert script.is_file()
    db = tmp_path / "bench.db"
    done = subprocess.run([sys.executable, str(script), str(log), "-d", str(db)], capture_output=True, text=True,
                          timeout=120)
    assert done.returncode == 0, done.stderr
    with sqlite3.connect(db) as conn:
        (name, timelimit, runcount, setup), = conn.execute("SELECT name, timelimit, runcount, setup FROM experiments")
        assert (name, timelimit, runcount, setup.strip()) == ("box_on_table_panda_barrett", 5.0, 3, "test sweep")
        planners = dict(conn.execute("SELECT id, name FROM plannerConfigs"))
        assert sorted(planners.values()) == sorted(OMPL_PLANNER_NAMES.values())
        rows = conn.execute("SELECT plannerid, seed, time, solved, status, graph_states, grasp_epsilon, "
                            "physics_success FROM runs ORDER BY id").fetchall()
        enums = dict(conn.execute("SELECT value, description FROM enums WHERE name = 'status'"))
        best = conn.execute("SELECT COUNT(*) FROM bestPlannerConfigs").fetchone()[0]
    assert [enums[v] for v in range(len(STATUS_ENUM))] == list(STATUS_ENUM)
    assert len(rows) == len(RUNS) and best == 2
    for (planner_id, seed, time_s, solved, status, states, epsilon, physics), r in zip(rows, RUNS):
        assert planners[planner_id] == OMPL_PLANNER_NAMES[r.planner]
        assert (seed, time_s, bool(solved), enums[status], states) == (r.seed, r.planning_time_s, r.solved,
                                                                        r.status, r.tree_size)
        assert (epsilon is None) == math.isnan(r.epsilon) and (epsilon is None or epsilon == r.epsilon)
        assert physics == {"held": 1, "failed": 0}.get(r.physics)


def test_cases_sweep_scenes_planners_and_seeds():
    config = ExperimentConfig(scene="shelf", robot="panda_barrett",
                              bench={"scenes": [{"scene": "shelf"},
                                                {"scene": "narrow_bin", "robot": "panda_gripper", "preshape": "open"}],
                                     "planners": ["grasp_rrt", "ranked_rrtconnect"], "seeds": [4, 9]})
    cases = bench_cases(config)
    assert len(cases) == 8 and len(set(cases)) == 8
    assert cases[0] == BenchCase("grasp_rrt", cases[0].scene, None, 4) and cases[0].scene.endswith("shelf.yaml")
    assert [c.seed for c in cases[:4]] == [4, 9, 4, 9]
    assert {(c.robot, c.preshape) for c in cases[4:]} == {("panda_gripper", "open")}
    # without bench scenes the config's own scene and robot are swept
    own = bench_cases(ExperimentConfig(scene="shelf", robot="panda_barrett", bench={"seeds": 1}))
    assert [(c.planner, c.robot) for c in own] == [("grasp_rrt", "panda_barrett"), ("ranked_rrtconnect", "panda_barrett")]


def test_an_in_process_sweep_matches_single_queries(box_config, box_result):
    config = box_config.model_copy(update={"bench": box_config.bench.model_copy(
        update={"planners": ["grasp_rrt"], "seeds": [box_config.seed]})})
    outcome = run_bench(config, workers=1)
    (only,) = outcome.runs
    assert only.solved and only.seed == box_result.seed
    assert only.epsilon == box_result.grasp.epsilon and only.tree_size == box_result.stats.tree_size
    # every PlanStats field is a column and carries the plan's value (its wall-clock time aside)
    stats = box_result.stats.to_dict()
    assert STATS_COLUMNS == tuple(stats) and set(STATS_COLUMNS) <= set(COLUMNS)
    assert {name: getattr(only, name) for name in STATS_COLUMNS if name != "planning_time_s"} == \
        {name: value for name, value in stats.items() if name != "planning_time_s"}
    assert only.trajectory_s == box_result.trajectory.duration
    assert only.path_length == pytest.approx(float(np.linalg.norm(np.diff(box_result.path, axis=0), axis=1).sum()))


# -- the sweep is checked before the first run -------------------------------------------------------

BOX_SCENE = Path(__file__).resolve().parent / "box_on_table.yaml"
GOOD_ENTRIES = [{"scene": str(BOX_SCENE)}, {"scene": str(BOX_SCENE), "robot": "panda_gripper", "preshape": "open"},
                {"scene": str(BOX_SCENE), "preshape": "wide"}]


def _sunk_box_scene(tmp_path) -> Path:
    """The box scene with the box 2 cm down into the table."""
    text = BOX_SCENE.read_text().replace("pose: {xyz: [0.5, 0.0, 0.05]}", "pose: {xyz: [0.5, 0.0, 0.03]}")
    assert "0.03]" in text
    path = tmp_path / "sunk_box.yaml"
    path.write_text(text)
    return path


BAD_FOURTH = {  # a bad fourth entry: (entry, error type, message)
    "scene file": (lambda tmp: {"scene": str(_sunk_box_scene(tmp))}, "SceneError",
                   r"sunk_box\.yaml: target: object 'box' starts inside 'table' \(obstacles\[0\]\) by 20\.0 mm"),
    "missing scene": (lambda tmp: {"scene": str(tmp / "nowhere.yaml")}, "ConfigError",
                      r"bench\.yaml: bench\.scenes\[3\]\.scene: scene file .*nowhere\.yaml not found"),
    "robot": (lambda tmp: {"scene": str(BOX_SCENE), "robot": "panda_octopus"}, "RobotError",
              r"bench\.yaml: bench\.scenes\[3\]\.robot: unknown robot 'panda_octopus'; available robots: "),
    "pre-shape": (lambda tmp: {"scene": str(BOX_SCENE), "robot": "panda_gripper", "preshape": "spherical"},
                  "ConfigError", r"bench\.yaml: bench\.scenes\[3\]\.preshape: unknown pre-shape 'spherical'; "
                                 r"available: open, wide, pinch \(hand 'panda_gripper'\)"),
}


@pytest.mark.parametrize("workers", [1, 2])
@pytest.mark.parametrize("bad", list(BAD_FOURTH))
def test_a_bad_fourth_scene_fails_before_the_first_run(tmp_path, monkeypatch, bad, workers):
    import yaml

    import graspplan.errors
    from graspplan.experiment import bench
    from graspplan.experiment.config import load_config

    make_entry, error, message = BAD_FOURTH[bad]
    path = tmp_path / "bench.yaml"
    path.write_text(yaml.safe_dump({"extends": str(Path(__file__).resolve().parent / "box_barrett.yaml"),
                                    "bench": {"planners": ["grasp_rrt"], "seeds": 2, "workers": workers,
                                              "scenes": GOOD_ENTRIES + [make_entry(tmp_path)]}}))

    def no_run(*args, **kwargs):
        raise AssertionError("a run started before the sweep was checked")

    monkeypatch.setattr(bench, "run_case", no_run)
    monkeypatch.setattr(bench, "task_runner", no_run)  # the sweep's process pool (graspplan.distributed)
    with pytest.raises(getattr(graspplan.errors, error), match=message):
        run_bench(load_config(path))  # a missing scene file is refused as the config loads


def test_a_checked_sweep_reuses_its_scenes_in_process(box_config, monkeypatch):
    from graspplan.experiment import pipeline

    prepared = []
    real_prepare = pipeline.prepare

    def counting_prepare(*args, **kwargs):
        prepared.append(kwargs.get("scene_file"))
        return real_prepare(*args, **kwargs)

    monkeypatch.setattr(pipeline, "prepare", counting_prepare)
    config = box_config.model_copy(update={"bench": box_config.bench.model_copy(
        update={"planners": ["grasp_rrt"], "seeds": [1, 2]})})
    outcome = run_bench(config, workers=1)
    assert [r.seed for r in outcome.runs] == [1, 2]
    assert prepared == [str(BOX_SCENE)]  # checked once before the runs, then reused by both
