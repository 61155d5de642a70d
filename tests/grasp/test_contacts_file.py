from pathlib import Path

import pytest

from graspplan.errors import ConfigError, ContactError
from graspplan.grasp.contacts_file import load_contacts_file

EXAMPLES = Path(__file__).resolve().parents[2] / "configs" / "contacts"

# file: (wrench dimension, components, rank, internal-force dimension, force closure, form closure)
EXPECTED = {
    "planar_two_fingers_weight.yaml": (3, 4, 3, 1, True, False),
    "planar_two_fingers_free_floating.yaml": (3, 4, 3, 1, True, False),
    "hard_and_soft_finger.yaml": (6, 7, 6, 1, True, False),
    "two_soft_fingers.yaml": (6, 8, 6, 2, True, False),
    "two_hard_fingers.yaml": (6, 6, 5, 1, False, False),
    "sphere_three_fingers.yaml": (6, 9, 6, 3, True, False),
    "square_four_frictionless.yaml": (3, 4, 3, 1, True, True),
    "square_three_frictionless.yaml": (3, 3, 3, 0, False, False),
    "cube_seven_frictionless.yaml": (6, 7, 6, 1, True, True),
    "cube_six_frictionless.yaml": (6, 6, 3, 3, False, False),
}


def test_every_example_file_is_covered():
    assert {p.name for p in EXAMPLES.glob("*.yaml")} == set(EXPECTED)


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_example_files(name):
    result = load_contacts_file(EXAMPLES / name).analyze()
    got = (result.dimension, result.grasp_matrix.shape[1], result.rank, result.internal_forces.dimension,
           result.force_closure, result.form_closure)
    assert got == EXPECTED[name]


def test_worked_grasp_forces_from_files():
    weight = load_contacts_file(EXAMPLES / "planar_two_fingers_weight.yaml").analyze()
    assert weight.grasp_forces.max_normal_force == pytest.approx(5 / (2 * 0.5))
    floating = load_contacts_file(EXAMPLES / "planar_two_fingers_free_floating.yaml").analyze()
    assert floating.grasp_forces.feasible and floating.grasp_forces.max_normal_force == pytest.approx(1.0)


GOOD_CONTACT = "{position: [0.05, 0, 0], normal: [-1, 0, 0], model: point_friction, friction: 0.5}"


@pytest.mark.parametrize(
    ("text", "error", "pattern"),
    [
        (f"contacts:\n  - {GOOD_CONTACT}\n  - {{position: [0, 0, 0.05], normal: [0, 0, 0], model: frictionless}}\n",
         ContactError, r"contacts\[1\]\.normal: must be a non-zero finite 3-vector"),
        (f"contacts:\n  - {GOOD_CONTACT}\n  - {{position: [0, .nan, 0.05], normal: [0, 0, 1], model: frictionless}}\n",
         ContactError, r"contacts\[1\]\.position: must be a finite"),
        ("contacts:\n  - {position: [0, 0, 1], normal: [0, 0, -1], model: point_friction, friction: -0.2}\n",
         ContactError, r"contacts\[0\]\.friction: must be a finite number >= 0"),
        ("contacts:\n  - {position: [0, 0, 1], normal: [0, 0, -1], model: glue}\n",
         ContactError, r"contacts\[0\]\.model: unknown model 'glue'; expected one of"),
        (f"contacts:\n  - {GOOD_CONTACT}\n  - {{position: [0, 0.05], normal: [0, -1], model: frictionless}}\n",
         ContactError, r"contacts\[1\]\.position: is 2D but contacts\[0\] is 3D"),
        ("contacts:\n  - {position: [0, 0, 1], normal: [0, 0, -1], model: frictionless, friction: 0.5}\n",
         ContactError, r"contacts\[0\]\.friction: a frictionless contact takes no friction"),
        (f"contacts:\n  - {GOOD_CONTACT}\n  - {GOOD_CONTACT[:-1]}, torsional_friction: 0.01}}\n",
         ContactError, r"contacts\[1\]\.torsional_friction: only a soft_finger contact"),
        ("contacts: []\n", ContactError, r"contacts: at least one contact is needed"),
        (f"torque_scale: 0\ncontacts:\n  - {GOOD_CONTACT}\n", ConfigError, r"torque_scale: must be a finite number > 0"),
        (f"torque_scale: -0.1\ncontacts:\n  - {GOOD_CONTACT}\n", ConfigError, r"torque_scale: must be a finite"),
        (f"center_of_mass: [0, .nan, 0]\ncontacts:\n  - {GOOD_CONTACT}\n", ConfigError, r"center_of_mass: must be"),
        (f"external_wrench: [0, -5, 0]\ncontacts:\n  - {GOOD_CONTACT}\n", ConfigError,
         r"external_wrench: must be 6 finite numbers for a spatial grasp"),
        (f"cone_edges: 2\ncontacts:\n  - {GOOD_CONTACT}\n", ConfigError, r"cone_edges: must be an integer >= 3"),
        (f"torque_scal: 0.1\ncontacts:\n  - {GOOD_CONTACT}\n", ConfigError, r"torque_scal: unknown key"),
        ("torque_scale: 0.1\n", ConfigError, r"contacts: required key is missing"),
        ("contacts:\n  - {position: [0, 0, 1], normal: [0, 0, x], model: frictionless}\n", ConfigError,
         r"contacts\[0\]\.normal\[2\]: Input should be a valid number"),
        ("contacts: [\n", ConfigError, r"invalid YAML at line"),
        ("", ConfigError, r"file is empty"),
    ],
)
def test_bad_files_name_the_file_and_the_field(tmp_path, text, error, pattern):
    path = tmp_path / "grasp.yaml"
    path.write_text(text)
    with pytest.raises(error, match=r"grasp\.yaml: " + pattern):
        load_contacts_file(path).analyze()


def test_missing_file(tmp_path):
    with pytest.raises(ConfigError, match=r"nothere\.yaml: file not found"):
        load_contacts_file(tmp_path / "nothere.yaml")
