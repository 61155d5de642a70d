import numpy as np
import pytest

from graspplan.errors import InputError
from graspplan.grasp import Contact, WrenchFrame

from .builders import pair_3d, planar_pair


def test_default_torque_scale_is_largest_contact_distance():
    contacts = [Contact(position=[0.03, 0, 0], normal=[-1, 0, 0]), Contact(position=[0, -0.08, 0], normal=[0, 1, 0])]
    frame = WrenchFrame.for_contacts(contacts, center_of_mass=[0.0, 0.02, 0.0])
    assert frame.torque_scale == pytest.approx(0.1)
    assert frame.dimension == 6


def test_force_wrenches_are_force_and_scaled_moment_about_com():
    frame = WrenchFrame.for_contacts(pair_3d("point_friction", "point_friction"), center_of_mass=[0, 0.01, 0],
                                     torque_scale=0.2)
    wrench = frame.force_wrenches(np.array([[0.1, 0.0, 0.0]]), np.array([[0.0, 0.0, 2.0]]))[0]
    # arm (0.1, -0.01, 0) x force (0, 0, 2) = (-0.02, -0.2, 0), divided by 0.2
    np.testing.assert_allclose(wrench, [0, 0, 2, -0.1, -1.0, 0])
    planar = WrenchFrame.for_contacts(planar_pair(), torque_scale=0.5)
    np.testing.assert_allclose(planar.force_wrenches(np.array([[0.1, 0.2]]), np.array([[1.0, 0.0]])), [[1, 0, -0.4]])


def test_scale_wrench_divides_moments_only():
    frame = WrenchFrame.for_contacts(planar_pair(), torque_scale=0.05)
    np.testing.assert_allclose(frame.scale_wrench([1, -5, 0.01]), [1, -5, 0.2])


@pytest.mark.parametrize(
    ("kwargs", "pattern"),
    [
        (dict(torque_scale=0.0), r"^torque_scale: must be a finite number > 0"),
        (dict(torque_scale=-1.0), r"^torque_scale: must be a finite number > 0"),
        (dict(torque_scale=np.nan), r"^torque_scale: must be a finite number > 0"),
        (dict(torque_scale="big"), r"^torque_scale: must be a number > 0"),
        (dict(center_of_mass=[0, 0]), r"^center_of_mass: must be a finite 3-vector"),
        (dict(center_of_mass=[0, np.nan, 0]), r"^center_of_mass: must be a finite 3-vector"),
    ],
)
def test_invalid_frame_parameters(kwargs, pattern):
    with pytest.raises(InputError, match=pattern):
        WrenchFrame.for_contacts(pair_3d("point_friction", "point_friction"), **kwargs)


def test_torque_scale_cannot_default_when_contacts_sit_at_com():
    with pytest.raises(InputError, match=r"^torque_scale: cannot default"):
        WrenchFrame.for_contacts([Contact(position=[0, 0, 0], normal=[1, 0, 0])])


def test_external_wrench_of_wrong_length():
    frame = WrenchFrame.for_contacts(planar_pair())
    with pytest.raises(InputError, match=r"^external_wrench: must be 3 finite numbers for a planar grasp"):
        frame.scale_wrench([0, 0, -4.9, 0, 0, 0])
