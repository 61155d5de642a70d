import json

import numpy as np
import pytest

from graspplan.errors import InputError
from graspplan.timing import Segment, Trajectory


def cubic_trajectory(k: int = 11) -> Trajectory:
    """q = [t^3, 2 - t^2] on t in [0, 1], with exact derivatives."""
    t = np.linspace(0.0, 1.0, k)
    q = np.column_stack([t**3, 2.0 - t**2])
    qd = np.column_stack([3.0 * t**2, -2.0 * t])
    qdd = np.column_stack([6.0 * t, -2.0 * np.ones_like(t)])
    return Trajectory(t=t, q=q, qd=qd, qdd=qdd, segments=(Segment("transit", 0, 6), Segment("lift", 6, k - 1)),
                      max_deviation=0.25)


def test_sample_reproduces_a_cubic_exactly_between_samples():
    trajectory = cubic_trajectory()
    times = np.array([0.0, 0.03, 0.47, 0.951, 1.0])
    q, qd, qdd = trajectory.sample(times)
    # Hermite on (q, qd) is exact for cubics, on (qd, qdd) for quadratics; qdd is linear here.
    np.testing.assert_allclose(q, np.column_stack([times**3, 2.0 - times**2]), atol=1e-14)
    np.testing.assert_allclose(qd, np.column_stack([3.0 * times**2, -2.0 * times]), atol=1e-14)
    np.testing.assert_allclose(qdd, np.column_stack([6.0 * times, -2.0 * np.ones_like(times)]), atol=1e-14)
    q_single, _, _ = trajectory.sample(0.5)
    assert q_single.shape == (2,)
    np.testing.assert_allclose(q_single, [0.125, 1.75], atol=1e-14)


def test_sample_outside_the_duration_is_an_input_error():
    with pytest.raises(InputError, match=r"within \[0, 1.0\]"):
        cubic_trajectory().sample(1.5)


def test_single_sample_trajectory_at_rest():
    trajectory = Trajectory.at_rest(np.array([0.1, 0.2]), "close")
    assert trajectory.duration == 0.0 and trajectory.segments == (Segment("close", 0, 0),)
    q, qd, _ = trajectory.sample(np.array([0.0, 0.0]))
    np.testing.assert_array_equal(q, [[0.1, 0.2], [0.1, 0.2]])
    np.testing.assert_array_equal(qd, np.zeros((2, 2)))


def test_arrays_are_read_only_copies():
    t = np.array([0.0, 1.0])
    q = np.zeros((2, 1))
    trajectory = Trajectory(t=t, q=q, qd=q, qdd=q, segments=(("motion", 0, 1),))
    t[1] = 5.0
    assert trajectory.t[1] == 1.0
    with pytest.raises(ValueError):
        trajectory.q[0, 0] = 1.0
    assert trajectory.segments == (Segment("motion", 0, 1),)


def test_csv_round_trip_is_exact(tmp_path):
    trajectory = cubic_trajectory()
    path = tmp_path / "out" / "trajectory.csv"
    trajectory.to_csv(path)
    back = Trajectory.from_csv(path)
    for name in ("t", "q", "qd", "qdd"):
        np.testing.assert_array_equal(getattr(back, name), getattr(trajectory, name))
    assert back.segments == trajectory.segments and back.max_deviation == 0.25
    assert [p.name for p in path.parent.iterdir()] == ["trajectory.csv"]  # no temporary left


def test_dict_round_trip_through_json_is_exact():
    trajectory = cubic_trajectory()
    back = Trajectory.from_dict(json.loads(json.dumps(trajectory.to_dict())))
    np.testing.assert_array_equal(back.qdd, trajectory.qdd)
    assert back.segments == trajectory.segments
    assert back.segment("lift") == Segment("lift", 6, 10)


def test_from_csv_names_the_file_for_a_foreign_file(tmp_path):
    path = tmp_path / "other.csv"
    path.write_text("a,b\n1,2\n")
    with pytest.raises(InputError, match="other.csv: not a graspplan trajectory CSV"):
        Trajectory.from_csv(path)


def test_from_csv_reports_bad_rows(tmp_path):
    path = tmp_path / "t.csv"
    cubic_trajectory().to_csv(path)
    lines = path.read_text().splitlines()
    lines[6] = lines[6].replace(",", ",x", 1)
    path.write_text("\n".join(lines))
    with pytest.raises(InputError, match="t.csv: unreadable value"):
        Trajectory.from_csv(path)


def test_from_dict_names_missing_keys():
    data = cubic_trajectory().to_dict()
    del data["qd"]
    with pytest.raises(InputError, match=r"missing \['qd'\]"):
        Trajectory.from_dict(data)


@pytest.mark.parametrize(
    ("change", "field"),
    [
        ({"t": [0.1, 0.2, 0.3]}, "t"),
        ({"t": [0.0, 0.2, 0.2]}, "t"),
        ({"q": np.zeros((2, 2))}, "q"),
        ({"qd": np.zeros((3, 1))}, "qd"),
        ({"qdd": [[0.0, 0.0], [np.nan, 0.0], [0.0, 0.0]]}, "qdd"),
        ({"segments": (("a", 0, 1),)}, "segments"),
        ({"segments": (("a", 0, 1), ("b", 0, 2))}, "segments[1]"),
        ({"segments": (("a;b", 0, 2),)}, "segments[0]"),
        ({"max_deviation": -1.0}, "max_deviation"),
    ],
)
def test_invalid_trajectories_name_the_field(change, field):
    fields = {"t": [0.0, 0.1, 0.2], "q": np.zeros((3, 2)), "qd": np.zeros((3, 2)), "qdd": np.zeros((3, 2)),
              "segments": (("a", 0, 2),)}
    fields.update(change)
    with pytest.raises(InputError) as info:
        Trajectory(**fields)
    assert info.value.field == field
