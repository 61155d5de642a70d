import pytest

from graspplan.errors import ConfigError
from graspplan.schema import StrictModel, load_yaml_model


class Inner(StrictModel):
    value: float


class Outer(StrictModel):
    name: str
    items: list[Inner]


def test_valid_file_loads(tmp_path):
    path = tmp_path / "ok.yaml"
    path.write_text("name: a\nitems: [{value: 1}, {value: 2.5}]\n")
    model = load_yaml_model(Outer, path)
    assert [item.value for item in model.items] == [1.0, 2.5]


def test_missing_file_names_the_file(tmp_path):
    with pytest.raises(ConfigError, match=r"nope\.yaml: file not found"):
        load_yaml_model(Outer, tmp_path / "nope.yaml")


def test_broken_yaml_names_line(tmp_path):
    path = tmp_path / "bad.yaml"
    path.write_text("name: a\nitems: [\n")
    with pytest.raises(ConfigError, match=r"bad\.yaml: invalid YAML at line \d+"):
        load_yaml_model(Outer, path)


def test_unknown_key_names_key_path(tmp_path):
    path = tmp_path / "extra.yaml"
    path.write_text("name: a\nitems: [{value: 1}, {value: 2, colour: red}]\n")
    with pytest.raises(ConfigError, match=r"extra\.yaml: items\[1\]\.colour: unknown key"):
        load_yaml_model(Outer, path)


def test_wrong_type_says_what_was_expected(tmp_path):
    path = tmp_path / "type.yaml"
    path.write_text("name: a\nitems: [{value: fast}]\n")
    with pytest.raises(ConfigError, match=r"items\[0\]\.value: Input should be a valid number"):
        load_yaml_model(Outer, path)


def test_empty_file(tmp_path):
    path = tmp_path / "empty.yaml"
    path.write_text("")
    with pytest.raises(ConfigError, match="file is empty"):
        load_yaml_model(Outer, path)


class Ranged(StrictModel):
    x: float = 1.0
    xs: list[float] = []
    scale: float | list[float] = 1.0


def test_yaml_exponent_numbers_are_numbers(tmp_path):
    from graspplan.schema import read_yaml

    path = tmp_path / "n.yaml"
    path.write_text("a: 1e2\nb: -5E-3\nc: 1.5e+3\nd: '1e2'\ne: 12\nf: e5\ng: 1e\n")
    assert read_yaml(path) == {"a": 100.0, "b": -0.005, "c": 1500.0, "d": "1e2", "e": 12, "f": "e5", "g": "1e"}
    assert load_yaml_model(Ranged, write(tmp_path, "x: 2e-1\n")).x == 0.2


def write(tmp_path, text):
    path = tmp_path / "m.yaml"
    path.write_text(text)
    return path


@pytest.mark.parametrize("text, field", [("x: .inf\n", "x"), ("x: .nan\n", "x"), ("xs: [1, -.inf]\n", r"xs\[1\]")])
def test_non_finite_numbers_are_refused_with_their_key(tmp_path, text, field):
    with pytest.raises(ConfigError, match=rf"m\.yaml: {field}: Input should be a finite number"):
        load_yaml_model(Ranged, write(tmp_path, text))


def test_a_string_is_not_a_number(tmp_path):
    with pytest.raises(ConfigError, match=r"x: Input should be a valid number \(got '0.1'\)"):
        load_yaml_model(Ranged, write(tmp_path, "x: '0.1'\n"))


def test_a_field_of_several_forms_names_the_users_key_and_the_form_meant(tmp_path):
    # pydantic reports one error per form (float, list[float]); the list form got further
    with pytest.raises(ConfigError) as info:
        load_yaml_model(Ranged, write(tmp_path, "scale: [1, 2, .nan]\n"))
    assert info.value.field == "scale[2]" and info.value.message == "Input should be a finite number (got nan)"


def test_check_value_names_the_flag():
    from graspplan.experiment.config import ExperimentConfig
    from graspplan.schema import check_value

    assert check_value(ExperimentConfig, "time_limit", 2, "--time-limit") == 2.0
    with pytest.raises(ConfigError, match=r"^--time-limit: Input should be a finite number \(got inf\)$"):
        check_value(ExperimentConfig, "time_limit", float("inf"), "--time-limit")
    with pytest.raises(ConfigError, match=r"^--seed: Input should be greater than or equal to 0 \(got -1\)$"):
        check_value(ExperimentConfig, "seed", -1, "--seed")
    from graspplan.experiment.config import BenchConfig

    assert check_value(BenchConfig, "seeds", 3, "--seeds") == 3  # a union field (a count or a list)
    with pytest.raises(ConfigError, match=r"^--seeds: "):
        check_value(BenchConfig, "seeds", 0, "--seeds")


@pytest.mark.parametrize("make, expected", [
    (lambda d: d, "not a file"),
    (lambda d: d / "missing.yaml", "file not found"),
    (lambda d: d / ("x" * 300 + ".yaml"), "cannot read the file: File name too long"),
    (lambda d: "", "expected a file name, got ''"),
])
def test_unreadable_input_names_are_one_error(tmp_path, make, expected):
    with pytest.raises(ConfigError, match=expected):
        load_yaml_model(Outer, make(tmp_path))
