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
