"""``bench: {engine: ray}``: the sweep's runs as Ray tasks give the runs an in-process sweep gives."""

from __future__ import annotations

from pathlib import Path

from graspplan.experiment.bench import run_bench
from graspplan.experiment.config import load_config

BOX_CONFIG = Path(__file__).resolve().parents[1] / "experiment" / "box_barrett.yaml"
# what depends on the plan, not on the machine's speed (the searches end at iteration budgets)
_PLAN_FIELDS = ("planner", "scene", "robot", "seed", "status", "solved", "epsilon", "score", "tree_size",
                "grasp_hypotheses", "grasps_evaluated", "iterations", "path_length", "trajectory_s")


def test_a_sweep_on_ray_matches_the_in_process_sweep():
    config = load_config(BOX_CONFIG)
    bench = config.bench.model_copy(update={"planners": ["grasp_rrt"], "seeds": [0, 1],
                                            "validate_physics": False})
    serial = run_bench(config.model_copy(update={"bench": bench}), workers=1)
    on_ray = run_bench(config.model_copy(update={"bench": bench.model_copy(update={"engine": "ray"})}), workers=2)
    assert len(on_ray.runs) == len(serial.runs) == 2
    for a, b in zip(serial.runs, on_ray.runs):
        assert {f: getattr(a, f) for f in _PLAN_FIELDS} == {f: getattr(b, f) for f in _PLAN_FIELDS}
    assert all(r.solved for r in on_ray.runs)
