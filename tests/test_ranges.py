import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest

from graspplan.errors import InputError
from graspplan.grasps.finger_forces import finger_forces
from graspplan.planning.scene_problem import HandGraspEvaluator
from graspplan.ranges import FRICTION_MARGIN, FRICTION_SCALE, Range, check_ranges, check_value, field_range, ranged


@dataclasses.dataclass(frozen=True)
class Params:
    rate: float = ranged(1.0, gt=0.0, le=10.0)
    steps: int = ranged(5, ge=1, le=100, why="each step costs a collision check")
    free: float = 3.0

    def __post_init__(self):
        check_ranges(self)


def test_values_inside_the_range_pass():
    assert Params(rate=10.0, steps=1).rate == 10.0


@pytest.mark.parametrize("changes, expected", [
    ({"rate": 0.0}, r"rate: expected a finite number in \(0, 10\], got 0.0"),
    ({"rate": math.inf}, r"rate: expected a finite number in \(0, 10\], got inf"),
    ({"rate": math.nan}, r"rate: expected a finite number in \(0, 10\], got nan"),
    ({"rate": "1"}, r"rate: expected a finite number in \(0, 10\], got '1'"),
    ({"steps": 101}, r"steps: expected an integer in \[1, 100\], got 101"),
    ({"steps": 2.0}, r"steps: expected an integer in \[1, 100\], got 2.0"),
    ({"steps": True}, r"steps: expected an integer in \[1, 100\], got True"),
])
def test_values_outside_the_range_name_the_field_and_the_range(changes, expected):
    with pytest.raises(ValueError, match=expected):
        Params(**changes)


def test_the_range_is_the_fields_metadata():
    rate, steps, free = dataclasses.fields(Params)
    assert field_range(rate) == Range(gt=0.0, le=10.0) and field_range(free) is None
    assert field_range(steps).why == "each step costs a collision check"
    assert field_range(steps).field_kwargs() == {"ge": 1, "le": 100}


def test_a_config_section_enforces_the_dataclass_range(tmp_path):
    from graspplan.errors import ConfigError
    from graspplan.experiment.config import section_model
    from graspplan.schema import parse_model

    section = section_model(Params)
    assert parse_model(section, {"rate": 2}).rate == 2.0
    with pytest.raises(ConfigError, match=r"f\.yaml: steps: Input should be less than or equal to 100 \(got 1000\)"):
        parse_model(section, {"steps": 1000}, source="f.yaml")


@pytest.mark.parametrize("value, expected", [(0.0, 0.0), (0.5, 0.5), (np.float64(0.25), 0.25), (1, 1.0)])
def test_check_value_returns_a_value_inside_the_range_as_a_float(value, expected):
    checked = check_value(value, Range(ge=0.0, le=1.0), field="x")
    assert checked == expected and type(checked) is float


@pytest.mark.parametrize("value", [-0.1, 1.5, math.nan, math.inf, True, "0.5", None])
def test_check_value_refuses_a_value_outside_naming_the_source_field_and_range(value):
    with pytest.raises(InputError) as info:
        check_value(value, Range(ge=0.0, lt=1.0), field="margin", source="Thing")
    assert str(info.value) == f"Thing: margin: expected a finite number in [0, 1), got {value!r}"
    assert info.value.field == "margin"


def test_the_friction_ranges_keep_the_planned_forces_inside_the_cones():
    # the margin's [0, 1) is the scale's (0, 1], scale = 1 - margin
    for margin in (0.0, 0.3, 0.999):
        assert FRICTION_MARGIN.contains(margin) and FRICTION_SCALE.contains(1.0 - margin)
    assert not FRICTION_MARGIN.contains(1.0) and not FRICTION_SCALE.contains(0.0)
    assert not FRICTION_MARGIN.contains(-0.1) and not FRICTION_SCALE.contains(1.1)


@pytest.fixture(scope="module")
def box_problem():
    import graspplan
    from graspplan.planning.scene_problem import problem_from_scene

    scene = graspplan.load_scene(Path(__file__).parent / "sim" / "box_on_table.yaml", robot="panda_salisbury")
    return scene, problem_from_scene(scene, preshape="wide", lift=False)


def test_a_hand_grasp_evaluator_takes_a_friction_margin_inside_its_range(box_problem):
    scene, problem = box_problem
    assert HandGraspEvaluator(scene, problem.model, friction_margin=0.0).friction_margin == 0.0


@pytest.mark.parametrize("bad", [-0.1, 1.0, 2.0, math.nan, "0.3"])
def test_a_hand_grasp_evaluator_refuses_a_friction_margin_outside_its_range(bad, box_problem):
    scene, problem = box_problem
    with pytest.raises(InputError) as info:
        HandGraspEvaluator(scene, problem.model, friction_margin=bad)
    assert str(info.value) == f"HandGraspEvaluator: friction_margin: expected a finite number in [0, 1), got {bad!r}"


@pytest.mark.parametrize("bad", [0.0, -0.5, 1.01, math.inf, None])
def test_finger_forces_refuse_a_friction_scale_outside_its_range(bad):
    from graspplan.robot.registry import load_robot

    hand = load_robot("panda_salisbury").hand
    with pytest.raises(InputError) as info:
        finger_forces(hand, np.zeros(hand.n_actuated), np.eye(4), [], [], np.zeros(6), center_of_mass=np.zeros(3),
                      effort_limits=np.ones(hand.n_actuated), friction_scale=bad)
    assert str(info.value) == f"friction_scale: expected a finite number in (0, 1], got {bad!r}"
