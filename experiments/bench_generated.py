"""The generated benchmark: both planners on oracle-feasible generated scenes, per family and hand.

Runs ``configs/bench_generated.yaml`` through graspplan's bench (:func:`graspplan.experiment.bench.run_bench`):
generated scenes of every family (tabletop, shelf, bin, wall) for every hand, kept when the
feasibility oracle finds a plan that holds in physics (:mod:`graspplan.experiment.oracle`), then
Grasp-RRT and the ranked baseline on each, physics on. Reports, per planner and "family/robot",
the success rate, the median planning time over all runs [s], the hold rate (the strict verdict's nominal run: held /
solved and validated) and the robust hold rate (the mean share of the perturbed trials held, the
config's ``physics.trials``: null when a group has no solved plan), with the feasible fraction of
the scenes the oracle checked and the split the objects came from.

``--split`` chooses the object split (default: evaluation, the split the issue's figures are
reported on; tune only on development). ``--quick`` runs a slice that finishes in about a minute
on an idle 2-core machine (longer when the machine is shared): one tabletop scene for the Panda
gripper (the first feasible of two seeds), one seed per planner, a 5 s planning budget, the oracle
cut to a 5 s search over a small grasp set and one physics verdict, and the planners' grasp set
the same small one, physics with 2 trials (the nominal verdict and one perturbed), all in one
process; those cuts make it a smoke test of the harness, not a
measurement. The oracle's answers and the grasp sets are cached, so a second run is quicker.

    python experiments/bench_generated.py --quick
    python experiments/bench_generated.py --split development --families tabletop,bin --robots panda_gripper --count 2

The bench's own outputs (results.csv, summary.json, plots, the generated scenes) go to
``experiments/results/bench_generated[_quick]/``; the last stdout line is one JSON object with
keys ``feasible_fraction``, ``split``, ``grasp_rrt`` and ``ranked_rrtconnect`` (each ``{family/robot:
{success_rate, median_s, hold_rate, robust_hold_rate}}``), ``failures`` (per planner and group, the
failure taxonomy), ``quick``, ``oracle_set``, ``runs``, ``scenes_checked``, ``trials`` and ``engine``
(the physics verdict's), ``expand_s`` and ``wall_s``.

``--oracle-set default`` gives the oracle the planners' default grasp set instead of its large one
(the baseline then reuses it): several times cheaper, and conservative (a scene it accepts has a
plan that held; it may reject scenes the large set would accept, so the scenes kept lean easier).
"""

from __future__ import annotations

import argparse
import json
import logging
import time
from pathlib import Path

EXPERIMENTS = Path(__file__).resolve().parent
REPO = EXPERIMENTS.parent
CONFIG = REPO / "configs" / "bench_generated.yaml"
RESULTS = EXPERIMENTS / "results"


def _configure(args):
    from graspplan.experiment.config import load_config
    from graspplan.grasps import SynthesisParams

    config = load_config(CONFIG)
    bench = config.bench
    entries = [e for e in bench.scenes if e.generate is not None]
    families = args.families.split(",") if args.families else None
    robots = args.robots.split(",") if args.robots else None
    if args.quick:
        families, robots = families or ["tabletop"], robots or ["panda_gripper"]
    entries = [e for e in entries if (families is None or e.generate in families) and (robots is None or e.robot in robots)]
    if not entries:
        raise SystemExit(f"no generated entry of {CONFIG} matches --families {args.families} --robots {args.robots}")
    update = {"split": args.split}
    if args.count is not None or args.quick:
        count = args.count or 1
        update.update(count=count, max_seeds=max(2 * count, 2) if args.quick else None)
    entries = [e.model_copy(update=update) for e in entries]
    changes = {"scenes": entries}
    if args.workers is not None or args.quick:
        changes["workers"] = args.workers or 1  # quick: one process (no second one loading everything)
    if args.seeds is not None or args.quick:
        changes["seeds"] = args.seeds or 1
    top: dict = {}
    if args.oracle_set == "default":
        changes["oracle"] = bench.oracle.model_copy(update={"synthesis": config.synthesis})
    if args.quick:
        small = SynthesisParams(n_normal=32, box_step=None, n_rolls=4)
        changes["oracle"] = bench.oracle.model_copy(update={"time_limit": 5.0, "max_validations": 1, "synthesis": small})
        top = {"time_limit": 5.0, "synthesis": small, "physics": config.physics.model_copy(update={"trials": 2})}
    if args.trials is not None:
        top["physics"] = config.physics.model_copy(update={"trials": args.trials})
    config = config.model_copy(update={"bench": bench.model_copy(update=changes), **top})
    config._source = CONFIG
    return config


def main(argv: list[str] | None = None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true", help="a one-scene slice (a smoke test, about a minute)")
    parser.add_argument("--split", default="evaluation", choices=("development", "evaluation"))
    parser.add_argument("--families", help="comma-separated families (default: all of the config)")
    parser.add_argument("--robots", help="comma-separated robots (default: all of the config)")
    parser.add_argument("--count", type=int, help="feasible scenes per family and robot (default: the config's)")
    parser.add_argument("--seeds", type=int, help="planner seeds per scene (default: the config's)")
    parser.add_argument("--trials", type=int, help="physics runs per plan, nominal and perturbed (default: the config's)")
    parser.add_argument("--workers", type=int, help="worker processes (default: the config's)")
    parser.add_argument("--oracle-set", choices=("large", "default"), default="large",
                        help="the oracle's grasp set: its large one (the config's) or the planners' default set, "
                        "which the baseline then shares (a cheaper, stricter oracle: it may reject scenes the large set "
                        "would accept, never accept one without a plan that held)")
    parser.add_argument("--out", type=Path, help="output directory (default experiments/results/bench_generated[_quick])")
    args = parser.parse_args(argv)
    for name in ("count", "seeds", "trials", "workers"):
        if getattr(args, name) is not None and getattr(args, name) < 1:
            parser.error(f"--{name} must be at least 1")
    logging.basicConfig(level=logging.WARNING, format="%(levelname)s %(name)s: %(message)s")
    from graspplan.experiment.quiet import quiet_cli

    quiet_cli()
    from graspplan.experiment.bench import feasibility_summary, run_bench, summarize_families, write_bench_outputs

    config = _configure(args)
    out = args.out or RESULTS / ("bench_generated_quick" if args.quick else "bench_generated")
    t0 = time.perf_counter()
    outcome = run_bench(config, scenes_dir=out / "scenes")
    write_bench_outputs(outcome, out, setup=f"experiments/bench_generated.py {' '.join(argv or [])}")
    families = summarize_families(outcome.runs)
    generated = feasibility_summary(outcome.generated) or {}
    figures = {
        "split": args.split,
        "feasible_fraction": generated.get("feasible_fraction"),
        "scenes_checked": generated.get("tried", 0),
        "runs": len(outcome.runs),
        "quick": args.quick,
        "oracle_set": "small (quick)" if args.quick else args.oracle_set,
    }
    for planner in config.bench.planners:
        figures[planner] = {key: {name: s[name] for name in ("success_rate", "median_s", "hold_rate", "robust_hold_rate")}
                            for key, s in families.get(planner, {}).items()}
    figures["failures"] = {planner: {key: s["failures"] for key, s in by_group.items()}
                           for planner, by_group in families.items()}
    figures.update(trials=config.physics.trials, engine=config.physics.engine, expand_s=outcome.expand_s,
                   wall_s=time.perf_counter() - t0)
    print(json.dumps(figures))
    return figures


if __name__ == "__main__":
    main()
