import json
from pathlib import Path

import pytest

from graspplan.cli import main

EXAMPLES = Path(__file__).resolve().parents[2] / "configs" / "contacts"
SPHERE = str(EXAMPLES / "sphere_three_fingers.yaml")
PLANAR = str(EXAMPLES / "planar_two_fingers_weight.yaml")  # epsilon_linf is quick in 2D


def test_report_is_readable(capsys):
    assert main(["analyze", SPHERE]) == 0
    out = capsys.readouterr().out
    assert "3 contacts, spatial (wrench dimension 6)" in out
    assert "force closure       yes" in out and "form closure        no" in out
    assert "grasp matrix        6 x 9, rank 6 (full)" in out
    assert "largest normal force 3.27 N" in out
    assert "not computed (--metrics epsilon_linf)" in out


def test_json_has_the_documented_keys(capsys):
    assert main(["analyze", SPHERE, "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert set(data) == {"dimension", "rank", "grasp_matrix", "internal_forces", "force_closure", "form_closure",
                         "epsilon_l1", "epsilon_linf", "volume", "min_singular_value", "isotropy", "grasp_forces"}
    assert data["epsilon_linf"] is None and data["force_closure"] is True
    assert data["grasp_forces"]["max_normal_force"] == pytest.approx(4.905 / 1.5)


def test_metrics_request_epsilon_linf(capsys):
    assert main(["analyze", PLANAR, "--json", "--metrics", "epsilon_l1,epsilon_linf"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["epsilon_linf"] >= data["epsilon_l1"] > 0 and data["volume"] is None
    assert main(["analyze", PLANAR, "--json", "--metrics", "all"]) == 0
    assert None not in json.loads(capsys.readouterr().out).values()


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("contacts:\n  - {position: [0.05, 0, 0], normal: [-1, 0, 0], model: frictionless}\n"
         "  - {position: [-0.05, 0, 0], normal: [1, 0, 0], model: frictionless}\n"
         "  - {position: [0, 0, 0.05], normal: [0, 0, 0], model: frictionless}\n",
         "contacts[2].normal: must be a non-zero finite 3-vector"),
        ("contacts: [\n", "invalid YAML"),
        ("torque_scale: -1\ncontacts:\n  - {position: [0.05, 0], normal: [-1, 0], model: frictionless}\n",
         "torque_scale: must be a finite number > 0"),
    ],
)
def test_bad_input_is_one_line_and_exit_2(tmp_path, capsys, text, message):
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    assert main(["analyze", str(path)]) == 2
    captured = capsys.readouterr()
    assert captured.out == ""
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1 and message in lines[0] and "bad.yaml" in lines[0]
    assert "Traceback" not in captured.err


def test_missing_file_and_unknown_metric_exit_2(tmp_path, capsys):
    assert main(["analyze", str(tmp_path / "none.yaml")]) == 2
    assert "none.yaml: file not found" in capsys.readouterr().err
    assert main(["analyze", SPHERE, "--metrics", "speed"]) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and "metrics: unknown metric 'speed'" in err
