import dataclasses
import math

import pytest

from graspplan.ranges import Range, check_ranges, field_range, ranged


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
