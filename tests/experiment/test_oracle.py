"""The feasibility oracle, the expansion of generated bench entries and the per-family report."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
import trimesh
import yaml

from graspplan.errors import ConfigError
from graspplan.experiment import oracle as oracle_module
from graspplan.experiment.bench import (
    BenchRun, GeneratedScenes, SeedVerdict, bench_cases, expand_generated, feasibility_summary, physics_columns,
    reason_kind, success_figure, summarize_families)
from graspplan.experiment.config import BenchScene, ExperimentConfig, OracleConfig, load_config
from graspplan.experiment.oracle import FeasibilityVerdict, check_feasible, feasibility_key
from graspplan.grasps import SynthesisParams

HERE = Path(__file__).resolve().parent
BOX_SCENE = HERE / "box_on_table.yaml"
# A small grasp set and budget: the box is easy, the test must be quick.
SMALL = OracleConfig(time_limit=20.0, max_validations=3,
                     synthesis=SynthesisParams(n_normal=32, box_step=0.03, n_rolls=4))


@pytest.fixture(scope="module")
def cache_dir(tmp_path_factory):
    """One cache for the module: the grasp sets are built once; each test asks its own question."""
    return tmp_path_factory.mktemp("cache")


@pytest.fixture(scope="module")
def config():
    return load_config(HERE / "box_barrett.yaml")


def _scene_copy(tmp_path: Path, name: str, **target_pose) -> Path:
    data = yaml.safe_load(BOX_SCENE.read_text())
    data["name"] = name
    if target_pose:
        data["target"]["pose"] = target_pose
    path = tmp_path / f"{name}.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


# -- the content key ----------------------------------------------------------------------------

def test_key_follows_content_not_names(tmp_path, config):
    key = feasibility_key(BOX_SCENE, None, config, SMALL)
    renamed = _scene_copy(tmp_path, "another_name")
    assert feasibility_key(renamed, None, config, SMALL) == key  # same content, other file and name
    moved = _scene_copy(tmp_path, "moved", xyz=[0.51, 0.0, 0.05])
    assert feasibility_key(moved, None, config, SMALL) != key
    assert feasibility_key(BOX_SCENE, "panda_gripper", config, SMALL) != key
    assert feasibility_key(BOX_SCENE, None, config, SMALL.model_copy(update={"time_limit": 21.0})) != key
    assert feasibility_key(BOX_SCENE, None, config.model_copy(update={"lift_height": 0.05}), SMALL) != key


def test_key_follows_mesh_file_bytes(tmp_path, config):
    mesh_path = tmp_path / "part.obj"
    trimesh.creation.box(extents=[0.04, 0.04, 0.06]).export(mesh_path)
    data = yaml.safe_load(BOX_SCENE.read_text())
    data["target"] = {"name": "part", "mesh": {"path": "part.obj"}, "pose": {"xyz": [0.5, 0.0, 0.03]}, "mass": 0.1}
    scene = tmp_path / "mesh_scene.yaml"
    scene.write_text(yaml.safe_dump(data))
    key = feasibility_key(scene, None, config, SMALL)
    trimesh.creation.box(extents=[0.04, 0.04, 0.061]).export(mesh_path)
    assert feasibility_key(scene, None, config, SMALL) != key


# -- the search ---------------------------------------------------------------------------------

def test_a_plain_box_on_a_table_is_feasible_and_the_answer_is_cached(tmp_path, cache_dir, config, monkeypatch):
    verdict = check_feasible(BOX_SCENE, config, oracle=SMALL, cache_dir=cache_dir)
    assert verdict.feasible and verdict.reason == "held"
    assert verdict.ranked_grasps > 0 and verdict.plans >= 1 and verdict.validations == verdict.plans
    cached = cache_dir / "oracle" / f"{verdict.key}.json"
    assert FeasibilityVerdict.from_dict(json.loads(cached.read_text())) == verdict

    def no_search(*args, **kwargs):
        raise AssertionError("the cached answer should have been used")

    monkeypatch.setattr(oracle_module, "_search", no_search)
    assert check_feasible(_scene_copy(tmp_path, "renamed"), config, oracle=SMALL, cache_dir=cache_dir) == verdict


def test_plans_that_fail_in_physics_are_set_aside_grasp_by_grasp(cache_dir, config, monkeypatch):
    """With a verdict that always fails, the oracle validates plan after plan, each ending in a
    different grasp, until max_validations or no grasp gives a plan, and calls the scene infeasible
    with the last physics reason."""
    grasps = []

    class Dropped:
        success = False
        reason = "object not lifted: its height changed by +0.000 m while the palm rose 0.100 m"

    def always_dropped(scene, result, **options):
        grasps.append(np.asarray(result.grasp.q_grasp))
        return Dropped()

    import graspplan.experiment.outputs as outputs

    monkeypatch.setattr(outputs, "validate_plan", always_dropped)
    oracle = SMALL.model_copy(update={"max_validations": 2})  # another question than the other tests'
    verdict = check_feasible(BOX_SCENE, config, oracle=oracle, cache_dir=cache_dir)
    assert not verdict.feasible
    assert 1 <= verdict.validations == len(grasps) == verdict.plans <= oracle.max_validations
    assert "every plan failed in physics" in verdict.reason and "object not lifted" in verdict.reason
    if verdict.validations < oracle.max_validations:
        assert "then no plan" in verdict.reason  # the grasps left gave none
    for i in range(len(grasps)):
        for j in range(i):
            assert np.linalg.norm(grasps[i] - grasps[j]) > 1e-6


SHORTCUT = SMALL.model_copy(update={"shortcut_hypotheses": 64})


def test_the_shortcut_searches_grasps_of_the_large_set():
    """The shortcut's grasps are some of the large set's (what makes a plan it finds a true answer
    of the large set's search), and there is none when it would not be a strict subsample."""
    from graspplan.experiment.oracle import shortcut_synthesis
    from graspplan.grasps import ObjectModel, build_grasp_set
    from graspplan.robot import load_robot
    from graspplan.scene import load_scene

    assert shortcut_synthesis(SMALL) is None  # 512 >= its 32 x 4 x 2 surface-ray hypotheses
    assert shortcut_synthesis(SHORTCUT.model_copy(update={"shortcut_hypotheses": None})) is None
    params = shortcut_synthesis(SHORTCUT)
    assert params == SMALL.synthesis.model_copy(update={"max_hypotheses": 64})
    robot = load_robot("panda_gripper")
    target = ObjectModel.from_scene_object(load_scene(BOX_SCENE).target)
    large = build_grasp_set(robot, target, SMALL.synthesis)
    small = build_grasp_set(robot, target, params)
    assert small.n_hypotheses == 64 < large.n_hypotheses and 0 < len(small) < len(large)
    rows = np.concatenate([large.T_obj_palm.reshape(len(large), -1), large.u], axis=1)
    for T, u in zip(small.T_obj_palm, small.u):
        assert np.min(np.abs(rows - np.concatenate([T.ravel(), u])).max(axis=1)) < 1e-9


def _searched_sets(monkeypatch) -> list:
    """Record the grasp set each search of the oracle prepares (its max_hypotheses: None for the large set)."""
    import graspplan.experiment.pipeline as pipeline

    sets = []
    real = pipeline.prepare

    def recording(config, *args, **kwargs):
        sets.append(config.synthesis.max_hypotheses)
        return real(config, *args, **kwargs)

    monkeypatch.setattr(pipeline, "prepare", recording)
    return sets


def _gripper(config):
    from graspplan.experiment.bench import _with_preshape

    return _with_preshape(config, "open")


def test_a_plan_the_shortcut_finds_that_holds_is_the_answer(cache_dir, config, monkeypatch):
    sets = _searched_sets(monkeypatch)
    verdict = check_feasible(BOX_SCENE, _gripper(config), robot="panda_gripper", oracle=SHORTCUT, cache_dir=cache_dir)
    assert verdict.feasible and verdict.shortcut and verdict.reason == "held"
    assert sets == [64]  # the large set was never synthesised nor searched
    assert 0 < verdict.ranked_grasps and verdict.validations >= 1


def test_when_the_shortcut_finds_nothing_that_holds_the_large_set_answers(cache_dir, config, monkeypatch):
    """Every shortcut plan fails in physics here: the answer is then the large set's search, the
    same as the oracle's without a shortcut (with its whole budget, physics verdicts and reasons)."""
    import graspplan.experiment.outputs as outputs

    sets = _searched_sets(monkeypatch)
    real = outputs.validate_plan

    class Dropped:
        success = False
        reason = "object not lifted: its height changed by +0.000 m while the palm rose 0.100 m"

    def fails_in_the_shortcut(scene, result, **options):
        return Dropped() if sets[-1] is not None else real(scene, result, **options)

    monkeypatch.setattr(outputs, "validate_plan", fails_in_the_shortcut)
    oracle = SHORTCUT.model_copy(update={"max_validations": 2})  # a question of its own
    verdict = check_feasible(BOX_SCENE, _gripper(config), robot="panda_gripper", oracle=oracle, cache_dir=cache_dir)
    assert sets == [64, None]
    assert verdict.feasible and not verdict.shortcut
    direct = check_feasible(BOX_SCENE, _gripper(config), robot="panda_gripper",
                            oracle=oracle.model_copy(update={"shortcut_hypotheses": None}), cache_dir=cache_dir)
    assert sets == [64, None, None] and not direct.shortcut
    same = ("feasible", "reason", "ranked_grasps", "plans", "validations")
    assert {k: getattr(verdict, k) for k in same} == {k: getattr(direct, k) for k in same}


def _caged_scene(tmp_path: Path) -> Path:
    data = yaml.safe_load(BOX_SCENE.read_text())
    data["name"] = "caged"
    # a closed cage 2 cm around the box: no hand gets near it
    cage = [("cage_top", [0.13, 0.13, 0.01], [0.5, 0.0, 0.125]),
            ("cage_front", [0.01, 0.13, 0.12], [0.43, 0.0, 0.06]),
            ("cage_back", [0.01, 0.13, 0.12], [0.57, 0.0, 0.06]),
            ("cage_left", [0.13, 0.01, 0.12], [0.5, 0.07, 0.06]),
            ("cage_right", [0.13, 0.01, 0.12], [0.5, -0.07, 0.06])]
    data["obstacles"] += [{"name": n, "primitive": {"type": "box", "extents": e}, "pose": {"xyz": p}}
                          for n, e, p in cage]
    scene = tmp_path / "caged.yaml"
    scene.write_text(yaml.safe_dump(data))
    return scene


@pytest.mark.parametrize("oracle", [SMALL, SHORTCUT], ids=["large set", "shortcut first"])
def test_a_target_walled_in_is_infeasible(tmp_path, cache_dir, config, monkeypatch, oracle):
    sets = _searched_sets(monkeypatch)
    verdict = check_feasible(_caged_scene(tmp_path), config, oracle=oracle, cache_dir=cache_dir)
    assert not verdict.feasible and verdict.plans == 0 and verdict.validations == 0 and not verdict.shortcut
    assert verdict.ranked_grasps == 0 and "no collision-free, reachable grasp" in verdict.reason
    assert sets == ([None] if oracle is SMALL else [64, None])  # infeasible: the large set was searched


def test_the_baseline_reports_grasps_the_ranking_dropped(tmp_path, cache_dir, config):
    """Walled in, every grasp's hand collides in the ranking: the baseline's failure is a blocked
    approach, each grasp of the set counted once."""
    from graspplan.experiment.pipeline import prepare, run_planner

    small = config.model_copy(update={"synthesis": SMALL.synthesis})
    prepared = prepare(small, scene_file=str(_caged_scene(tmp_path)), planner="ranked_rrtconnect",
                       cache_dir=cache_dir)
    result = run_planner(prepared, "ranked_rrtconnect", seed=0, time_limit=5.0)
    ranking = prepared.ranking.complete()  # the lazy ranking the baseline consumed, whole
    assert len(ranking) > 0 and not ranking.valid
    assert result.failure == "no_collision_free_approach"
    assert result.stats.approaches_blocked + result.stats.approaches_unreachable == len(ranking)
    assert result.stats.approaches_blocked == sum(g.status == "hand_in_collision" for g in ranking.grasps) > 0


# -- expanding generated entries ------------------------------------------------------------------

def test_generated_entries_keep_the_first_feasible_seeds(tmp_path, monkeypatch):
    """With an oracle that accepts odd seeds only, an entry asking for 2 scenes keeps seeds 1 and
    3, having checked 4; the cases name the family and split."""
    asked = []

    def odd_seeds(path, config, *, robot, oracle, cache_dir):
        seed = int(Path(path).stem.rsplit("_", 1)[1])
        asked.append(seed)
        return FeasibilityVerdict(seed % 2 == 1, "held" if seed % 2 else "no plan", 3, 1, 1, 0.1, 0.2, "k", False)

    monkeypatch.setattr(oracle_module, "check_feasible", odd_seeds)
    config = ExperimentConfig(scene=str(BOX_SCENE), bench={
        "planners": ["grasp_rrt"], "seeds": 2, "workers": 1,
        "scenes": [{"generate": "bin", "split": "development", "count": 2, "robot": "panda_gripper"}]})
    generated = expand_generated(config, tmp_path / "scenes", workers=1)
    (entry,) = generated
    assert asked == [0, 1, 2, 3] and entry.tried == 4
    assert [Path(p).name for p in entry.feasible] == ["bin_development_0001.yaml", "bin_development_0003.yaml"]
    assert all(p.is_file() for p in entry.feasible)
    summary = feasibility_summary(generated)
    assert summary["feasible_fraction"] == 0.5 and summary["tried"] == 4
    cases = bench_cases(config, generated)
    assert [(Path(c.scene).name, c.seed, c.family, c.split) for c in cases] == [
        ("bin_development_0001.yaml", 0, "bin", "development"), ("bin_development_0001.yaml", 1, "bin", "development"),
        ("bin_development_0003.yaml", 0, "bin", "development"), ("bin_development_0003.yaml", 1, "bin", "development")]


SHUFFLED_FAMILIES = ("tabletop", "shelf", "bin")


class _ShuffledJobs:
    """Questions answered in a random order (as a pool's workers finish them): the answer is a
    fixed function of the seed, so any order must keep the scenes the sequential search keeps."""

    def __init__(self, rng, feasible):
        self.rng, self.feasible = rng, feasible
        self.pending: list[tuple[int, tuple]] = []
        self.asked: list[tuple[int, int]] = []
        self.most_in_flight = 0

    def submit(self, fn, job):
        ticket = len(self.asked)
        tag = SHUFFLED_FAMILIES.index(job[0])  # the test's entries: one per family
        self.pending.append((ticket, tag, job))
        self.asked.append((tag, job[4]))
        self.most_in_flight = max(self.most_in_flight, len(self.pending))
        return ticket

    def next_done(self):
        ticket, tag, job = self.pending.pop(int(self.rng.integers(len(self.pending))))
        seed = job[4]
        return ticket, SeedVerdict(seed, f"{job[0]}_{seed}", self.feasible(tag, seed), "", 0.0, False)


def _sequential(entry, feasible_seed) -> list[int]:
    checked, found = [], 0
    for seed in entry.seeds:
        if found >= entry.count:
            break
        checked.append(seed)
        found += feasible_seed(seed)
    return checked


@pytest.mark.parametrize("capacity", [1, 2, 3, 5])
def test_answers_in_any_order_keep_the_scenes_and_ask_only_what_the_seed_order_asks(capacity):
    """However many questions are in flight and whatever order they finish in, every entry keeps
    the same seeds as the search in seed order, having asked exactly the seeds that search asks,
    and the workers are kept busy (at first, every seed an entry certainly needs, up to the worker
    count)."""
    from graspplan.experiment.bench import _check_seeds, _EntrySeeds

    rng = np.random.default_rng(capacity)
    for _ in range(20):
        entries = [BenchScene(generate=family, split="development", robot="panda_gripper",
                              count=int(rng.integers(1, 4)), max_seeds=int(rng.integers(4, 9)))
                   for family in SHUFFLED_FAMILIES]
        table = rng.random((len(entries), 16)) < 0.4

        def feasible(tag, seed):
            return bool(table[tag, seed])

        jobs = _ShuffledJobs(rng, feasible)
        states = [_EntrySeeds(e) for e in entries]
        _check_seeds(states, jobs, capacity, "unused", None, 0)
        for tag, (entry, state) in enumerate(zip(entries, states)):
            expected = _sequential(entry, lambda seed: feasible(tag, seed))
            assert sorted(s for t, s in jobs.asked if t == tag) == expected
            assert [v.seed for v in state.verdicts()] == expected
        # the first round fills the workers with every seed each entry certainly needs
        assert jobs.most_in_flight == min(capacity, sum(min(e.count, len(e.seeds)) for e in entries))


def test_generated_entries_are_checked_at_load(tmp_path):
    def config_with(entry) -> Path:
        path = tmp_path / "bench.yaml"
        path.write_text(yaml.safe_dump({"scene": str(BOX_SCENE), "bench": {"scenes": [entry]}}))
        return path

    for entry, message in [
        ({"generate": "tabletop", "robot": "panda_gripper"}, "needs 'split'"),
        ({"generate": "tabletop", "split": "development"}, "needs 'robot'"),
        ({"generate": "kitchen", "split": "development", "robot": "panda_gripper"}, "Input should be 'tabletop'"),
        ({"generate": "bin", "scene": "shelf", "split": "evaluation", "robot": "panda_gripper"}, "exactly one"),
        ({"scene": "shelf", "count": 3}, "only with 'generate'"),
        ({"generate": "bin", "split": "test", "robot": "panda_gripper"}, "development"),
        ({"generate": "bin", "split": "evaluation", "robot": "panda_gripper", "count": 5, "max_seeds": 2},
         "below count"),
    ]:
        with pytest.raises(ConfigError, match=message) as raised:
            load_config(config_with(entry))
        assert "bench.scenes[0]" in str(raised.value)
    assert BenchScene(generate="wall", split="evaluation", robot="x", count=4).seeds == range(0, 12)


@pytest.mark.parametrize("change, field", [({"robot": "ur10"}, "bench.scenes[1].robot"),
                                           ({"preshape": "fist"}, "bench.scenes[1].preshape")])
def test_a_bad_generated_entry_fails_before_any_scene_is_generated(tmp_path, change, field):
    from graspplan.errors import InputError
    from graspplan.experiment.bench import run_bench

    entry = {"generate": "shelf", "split": "evaluation", "count": 2, "robot": "panda_barrett", **change}
    config = ExperimentConfig(scene=str(BOX_SCENE), bench={"planners": ["grasp_rrt"], "seeds": 1, "workers": 1,
                                                           "scenes": [{"scene": str(BOX_SCENE)}, entry]})
    with pytest.raises(InputError) as raised:
        run_bench(config, scenes_dir=tmp_path / "scenes")
    assert raised.value.field == field
    assert not (tmp_path / "scenes").exists()


# -- the per-family report ----------------------------------------------------------------------

def _run(planner, family, robot, solved, physics="", failure="", reason="", t=1.0, scene="s0", robust=math.nan,
         compared=""):
    nan = math.nan
    columns = {**physics_columns(None), "physics": physics, "physics_reason": reason, "robust_hold_rate": robust,
               "compare_physics": compared}
    return BenchRun(planner=planner, scene=scene, robot=robot, seed=0, status="solved" if solved else "timeout",
                    solved=solved, planning_time_s=t, path_length=nan, trajectory_s=nan, epsilon=nan, score=nan,
                    tree_size=1, collision_checks=1, grasp_hypotheses=1, grasps_evaluated=1, iterations=1,
                    **columns, message="", family=family, split="development", failure=failure)


def test_family_summary_worked_example():
    runs = (
        _run("grasp_rrt", "bin", "panda_gripper", True, "held", t=0.5, scene="a", robust=0.8, compared="held"),
        _run("grasp_rrt", "bin", "panda_gripper", True, "failed", "physics_failed",
             "object slipped 0.012 m relative to the palm (limit 0.010 m)", t=1.5, scene="a", robust=0.2,
             compared="held"),
        _run("grasp_rrt", "bin", "panda_gripper", True, "held", t=2.5, scene="b", robust=0.5),
        _run("grasp_rrt", "bin", "panda_gripper", False, failure="not_force_closure", t=10.0, scene="b"),
        _run("ranked_rrtconnect", "bin", "panda_gripper", False, failure="no_reachable_grasp", t=3.0),
    )
    s = summarize_families(runs)
    g = s["grasp_rrt"]["bin/panda_gripper"]
    assert g["runs"] == 4 and g["scenes"] == 2
    assert g["success_rate"] == 0.75 and g["median_s"] == 2.0
    assert g["hold_rate"] == pytest.approx(2 / 3) and g["held_rate"] == 0.5
    assert g["robust_hold_rate"] == pytest.approx(0.5)  # (0.8 + 0.2 + 0.5) / 3: the mean over validated runs
    assert g["engine_agreement"] == 0.5  # of the two runs a second engine judged, one verdict agreed
    assert g["failures"] == {"physics_failed": 1, "not_force_closure": 1}
    assert g["physics_failures"] == {"object slipped": 1}
    b = s["ranked_rrtconnect"]["bin/panda_gripper"]
    assert b["success_rate"] == 0.0 and b["hold_rate"] is None and b["robust_hold_rate"] is None
    assert b["engine_agreement"] is None and b["failures"] == {"no_reachable_grasp": 1}


def test_reason_kinds_drop_the_numbers():
    assert reason_kind("object not lifted: its height changed by +0.000 m while the palm rose 0.100 m") == \
        "object not lifted"
    assert reason_kind("the trajectory does not lift the hand (the palm rose 0.002 m)") == \
        "the trajectory does not lift the hand"
    assert reason_kind("the hand no longer touches the object at the end of the hold") == \
        "the hand no longer touches the object at the end of the hold"


def test_success_plot_shows_solved_and_held_and_its_labels_do_not_overlap():
    families = ("tabletop", "shelf", "bin", "wall")
    robots = ("panda_gripper", "panda_barrett", "panda_allegro")
    runs = tuple(_run(p, f, r, True, "held" if i % 2 else "failed", scene=f"{f}_{i}")
                 for p in ("grasp_rrt", "ranked_rrtconnect") for f in families for r in robots for i in range(2))
    figure = success_figure(runs)
    figure.canvas.draw()
    ax = figure.axes[0]
    renderer = figure.canvas.get_renderer()
    boxes = [t.get_window_extent(renderer) for t in ax.get_xticklabels()]
    assert len(boxes) == 12
    for a, b in zip(boxes, boxes[1:]):
        assert a.x1 < b.x0, "neighbouring group labels overlap"
    # per planner: a solved bar (all 1) and a held bar (1/2) per group
    heights = sorted({round(p.get_height(), 6) for p in ax.patches})
    assert heights == [0.5, 1.0]
    assert {t.get_text() for t in ax.get_legend().get_texts()} == {
        "grasp_rrt solved", "grasp_rrt held in physics", "ranked_rrtconnect solved", "ranked_rrtconnect held in physics"}


def test_generated_scenes_round_trip_to_dict():
    g = GeneratedScenes("shelf", "evaluation", "panda_barrett",
                        (SeedVerdict(0, "/x/shelf_evaluation_0000.yaml", False, "no plan", 1.0, False),), ())
    assert g.to_dict()["tried"] == 1 and g.to_dict()["feasible"] == 0
