import dataclasses
import json

import numpy as np
import pytest

from graspplan.errors import InputError
from graspplan.grasp import METRICS, analyze, epsilon_l1, primitive_wrenches

from .builders import moved, pair_3d, planar_pair, random_rotation, sphere_grasp

KEYS = {"dimension", "rank", "grasp_matrix", "internal_forces", "force_closure", "form_closure", "epsilon_l1",
        "epsilon_linf", "volume", "min_singular_value", "isotropy"}


def test_to_dict_has_exactly_the_documented_keys_and_is_json():
    without = analyze(planar_pair()).to_dict()
    assert set(without) == KEYS and set(without["internal_forces"]) == {"dimension", "basis"}
    assert without["epsilon_linf"] is None
    with_forces = analyze(planar_pair(), external_wrench=[0, -5, 0]).to_dict()
    assert set(with_forces) == KEYS | {"grasp_forces"}
    assert set(with_forces["grasp_forces"]) == {"feasible", "forces", "max_normal_force"}
    assert json.loads(json.dumps(with_forces)) == with_forces
    np.testing.assert_allclose(with_forces["internal_forces"]["basis"], [np.array([1, 0, 1, 0]) / np.sqrt(2)])
    assert with_forces["grasp_forces"]["max_normal_force"] == pytest.approx(5.0)


def test_planar_pair_result():
    result = analyze(planar_pair(), metrics=METRICS)
    assert result.dimension == 3 and result.rank == 3 and result.grasp_matrix.shape == (3, 4)
    assert result.force_closure and not result.form_closure
    assert result.epsilon_l1 == pytest.approx(epsilon_l1(primitive_wrenches(planar_pair())))
    assert result.epsilon_linf >= result.epsilon_l1 > 0
    assert result.isotropy == pytest.approx(1.0)
    with pytest.raises(dataclasses.FrozenInstanceError):
        result.rank = 2
    with pytest.raises(ValueError):
        result.grasp_matrix[0, 0] = 1.0


def test_every_measure_is_zero_without_force_closure():
    result = analyze(pair_3d("point_friction", "point_friction"), metrics=METRICS)
    assert not result.force_closure and result.rank == 5 and result.internal_forces.dimension == 1
    assert [getattr(result, name) for name in METRICS] == [0.0] * len(METRICS)


def test_metrics_selects_what_is_computed():
    result = analyze(planar_pair(), metrics=["epsilon_linf"])
    assert result.epsilon_linf > 0 and result.epsilon_l1 is None and result.volume is None
    with pytest.raises(InputError, match=r"^metrics: unknown metric 'speed'; expected some of epsilon_l1"):
        analyze(planar_pair(), metrics=["speed"])


def test_rigid_transform_keeps_rank_closure_and_singular_values():
    rng = np.random.default_rng(20)
    for _ in range(15):
        contacts = sphere_grasp(rng, 3, mu=0.5) + pair_3d("soft_finger", "point_friction")
        R, t = random_rotation(rng, 3), rng.normal(size=3)
        a = analyze(contacts, torque_scale=0.05)
        b = analyze(moved(contacts, R, t), center_of_mass=t, torque_scale=0.05)
        assert (a.rank, a.force_closure, a.form_closure) == (b.rank, b.force_closure, b.form_closure)
        assert a.internal_forces.dimension == b.internal_forces.dimension
        assert b.min_singular_value == pytest.approx(a.min_singular_value, rel=1e-9)
        assert b.isotropy == pytest.approx(a.isotropy, rel=1e-9)


def test_epsilon_positive_exactly_when_force_closure():
    rng = np.random.default_rng(21)
    closures = []
    for _ in range(60):
        result = analyze(sphere_grasp(rng, int(rng.integers(2, 5)), mu=rng.uniform(0.05, 0.7)))
        assert (result.epsilon_l1 > 0) == result.force_closure == (result.isotropy > 0)
        closures.append(result.force_closure)
    assert any(closures) and not all(closures)
