from pathlib import Path

import pytest

from graspplan.errors import ConfigError, RobotError
from graspplan.experiment.config import (
    BaselineSection,
    ExperimentConfig,
    GraspRRTSection,
    available_scenes,
    load_config,
    params_from_section,
)
from graspplan.planning.baseline import BaselineParams
from graspplan.planning.grasp_rrt import GraspRRTParams

REPO = Path(__file__).resolve().parents[2]
CONFIGS = REPO / "configs"


def write(path: Path, text: str) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text)
    return path


def test_tabletop_barrett_takes_base_values_and_overrides_them():
    config = load_config(CONFIGS / "tabletop_barrett.yaml")
    assert config.scene_path == REPO / "envs" / "scenes" / "tabletop_clutter.yaml"
    assert config.robot == "panda_barrett" and config.planner.preshape == "spherical"
    params = config.grasp_rrt_params()
    assert isinstance(params, GraspRRTParams)
    assert (params.p_grasp, params.aim, params.random_roll, params.lift_height) == (0.3, "center", True, 0.1)
    assert params.step_size == GraspRRTParams().step_size  # untouched fields keep the planner's default
    assert config.outputs.replay and config.outputs.validate_physics
    assert config.source == CONFIGS / "tabletop_barrett.yaml"


@pytest.mark.parametrize("path", sorted(CONFIGS.glob("*.yaml")), ids=lambda p: p.name)
def test_every_shipped_experiment_config_loads(path):
    config = load_config(path)
    assert config.scene_path.is_file()
    config.grasp_rrt_params(), config.baseline_params()


def test_sections_mirror_the_planner_dataclasses_defaults_included():
    assert params_from_section(GraspRRTParams, GraspRRTSection(), lift_height=0.1,
                               lift_direction=(0.0, 0.0, 1.0)) == GraspRRTParams()
    assert params_from_section(BaselineParams, BaselineSection(), lift_height=0.1,
                               lift_direction=(0.0, 0.0, 1.0)) == BaselineParams()
    # a field the schema would miss or mistype shows up here:
    assert set(GraspRRTSection.model_fields) == {f for f in GraspRRTParams.__dataclass_fields__} - {
        "lift_height", "lift_direction"}


def test_extends_deep_merges_and_the_extending_file_wins(tmp_path):
    write(tmp_path / "a.yaml", "scene: shelf\nplanner: {grasp_rrt: {p_grasp: 0.2, step_size: 0.5}}\n"
                               "timing: {velocity_limits: {panda_joint1: 1.0}}\n")
    write(tmp_path / "b.yaml", "planner: {grasp_rrt: {step_size: 0.4}}\nseed: 3\n")
    child = write(tmp_path / "c.yaml", "extends: [a.yaml, b.yaml]\nplanner: {grasp_rrt: {p_grasp: 0.7}}\n"
                                       "timing: {velocity_limits: {panda_joint2: 2.0}}\n")
    config = load_config(child)
    params = config.grasp_rrt_params()
    assert (params.p_grasp, params.step_size, config.seed, config.scene) == (0.7, 0.4, 3, "shelf")
    assert config.timing.velocity_limits == {"panda_joint1": 1.0, "panda_joint2": 2.0}  # mappings merge


def test_scene_paths_are_relative_to_the_file_that_names_them(tmp_path):
    scene = (REPO / "envs" / "scenes" / "narrow_bin.yaml").read_text()
    write(tmp_path / "parent" / "scenes" / "bin.yaml", scene)
    write(tmp_path / "parent" / "p.yaml", "scene: scenes/bin.yaml\n")
    child = write(tmp_path / "child" / "c.yaml", "extends: ../parent/p.yaml\n")
    assert load_config(child).scene_path == tmp_path / "parent" / "scenes" / "bin.yaml"


def test_extends_cycle_is_refused_with_the_chain(tmp_path):
    write(tmp_path / "a.yaml", "extends: b.yaml\nscene: shelf\n")
    write(tmp_path / "b.yaml", "extends: a.yaml\n")
    with pytest.raises(ConfigError, match="cycle") as info:
        load_config(tmp_path / "a.yaml")
    assert "a.yaml -> " in str(info.value) and "b.yaml" in str(info.value)


def test_missing_parent_names_the_extends_key(tmp_path):
    child = write(tmp_path / "c.yaml", "extends: nowhere.yaml\nscene: shelf\n")
    with pytest.raises(ConfigError) as info:
        load_config(child)
    assert info.value.field == "extends" and "nowhere.yaml" in info.value.message


def test_an_error_names_the_file_that_set_the_bad_key(tmp_path):
    write(tmp_path / "base.yaml", "scene: shelf\ntiming: {velocity_scale: fast}\n")
    child = write(tmp_path / "c.yaml", "extends: base.yaml\nseed: 1\n")
    with pytest.raises(ConfigError) as info:
        load_config(child)
    assert info.value.source == str(tmp_path / "base.yaml")
    assert info.value.field == "timing.velocity_scale" and "valid number" in info.value.message
    bad_child = write(tmp_path / "d.yaml", "extends: base.yaml\ntiming: {velocity_scale: 0.5, bogus: 1}\n")
    with pytest.raises(ConfigError) as info:
        load_config(bad_child)
    assert info.value.source == str(bad_child) and info.value.field == "timing.bogus"
    assert info.value.message == "unknown key"


@pytest.mark.parametrize("text, field, expected", [
    ("scene: shelf\nplanner: {name: rrt_star}\n", "planner.name", "'grasp_rrt' or 'ranked_rrtconnect'"),
    ("scene: shelf\nplanner: {grasp_rrt: {p_grasp: 1.5}}\n", "planner.grasp_rrt.p_grasp", "less than or equal to 1"),
    ("scene: shelf\nplanner: {grasp_rrt: {limits: {max_translation: 0}}}\n", "planner.grasp_rrt.limits.max_translation",
     "greater than or equal to 0.0001"),
    ("scene: shelf\nplanner: {grasp_rrt: {aim: middle}}\n", "planner.grasp_rrt", "aim: expected 'surface' or 'center'"),
    ("scene: shelf\ntime_limit: .inf\n", "time_limit", "finite number"),
    ("scene: shelf\ntime_limit: 1e5\n", "time_limit", "less than or equal to 3600"),
    ("scene: shelf\nlift_height: .inf\n", "lift_height", "finite number"),
    ("scene: shelf\ntiming: {control_rate_hz: 1.0e-9}\n", "timing.control_rate_hz", "greater than or equal to 10"),
    ("scene: shelf\ntiming: {control_rate_hz: 1e7}\n", "timing.control_rate_hz", "less than or equal to 10000"),
    ("scene: shelf\ntiming: {velocity_limits: {panda_joint1: 1e-12}}\n", "timing.velocity_limits.panda_joint1",
     "greater than or equal to 0.001"),
    ("scene: shelf\nsynthesis: {box_step: 1.0e-6}\n", "synthesis.box_step", "greater than or equal to 0.002"),
    ("scene: shelf\nbench: {seeds: [1, .nan]}\n", "bench.seeds[1]", "valid integer"),
    ("scene: shelf\nrobot: kuka_iiwa\n", "robot", "unknown robot 'kuka_iiwa'; available robots: "),
    ("scene: shelf\ntime_limit: 0\n", "time_limit", "greater than 0"),
    ("scene: shelf\nseed: 1.5\n", "seed", "valid integer"),
    ("scene: shelf\nbench: {seeds: 0}\n", "bench.seeds", "greater than or equal to 1"),
    ("scene: nowhere\n", "scene", "shipped scenes: " + ", ".join(available_scenes())),
    ("scene: missing/scene.yaml\n", "scene", "not found"),
    ("robot: panda_barrett\n", "scene", "required key is missing"),
    ("scene: shelf\nphysics: {trials: 0}\n", "physics.trials", "greater than or equal to 1"),
    ("scene: shelf\nphysics: {engine: bullet}\n", "physics.engine", "'pybullet' or 'mujoco'"),
    ("scene: shelf\nphysics: {squeeze: full}\n", "physics.squeeze", "'plan' or 'limits'"),
    ("scene: shelf\nphysics: {engine: mujoco, compare_engine: mujoco}\n", "physics",
     "compare_engine must differ from engine"),
    ("scene: shelf\nphysics: {trails: 3}\n", "physics.trails", "unknown key"),
    ("scene: shelf\nphysics: {trials: 1001}\n", "physics.trials", "less than or equal to 1000"),
])
def test_bad_values_name_the_key_and_what_was_expected(tmp_path, text, field, expected):
    path = write(tmp_path / "c.yaml", text)
    with pytest.raises((ConfigError, RobotError)) as info:  # an unknown robot is a RobotError, blaming the config
        load_config(path)
    assert info.value.source == str(path) and info.value.field == field
    assert expected in info.value.message


@pytest.mark.parametrize("text, expected", [("", "file is empty"), ("[1, 2]", "mapping"),
                                            ("scene: [unclosed\n", "invalid YAML at line")])
def test_files_that_are_not_configs(tmp_path, text, expected):
    path = write(tmp_path / "c.yaml", text)
    with pytest.raises(ConfigError, match=expected.replace("[", r"\[")):
        load_config(path)


def test_physics_section_defaults_and_values():
    assert ExperimentConfig(scene="shelf").physics.model_dump() == {"engine": "pybullet", "compare_engine": None,
                                                                   "trials": 1, "squeeze": "plan"}
    physics = ExperimentConfig(scene="shelf", physics={"compare_engine": "mujoco", "trials": 5}).physics
    assert (physics.engine, physics.compare_engine, physics.trials) == ("pybullet", "mujoco", 5)


def test_bench_seeds_count_or_list():
    assert ExperimentConfig(scene="shelf", bench={"seeds": 3}).bench.seed_list == (0, 1, 2)
    assert ExperimentConfig(scene="shelf", bench={"seeds": [5, 7]}).bench.seed_list == (5, 7)
