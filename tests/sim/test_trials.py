"""Perturbed trials: where the object goes, what changes, and what the seed decides."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from graspplan.errors import InputError
from graspplan.scene.geometry import penetration_depth
from graspplan.sim.trials import Perturbation, PerturbationRanges, draw_trials, perturbed_target


def test_perturbed_target_turns_about_the_vertical_through_its_centre_of_mass(box_scene):
    target = dataclasses.replace(box_scene.target, center_of_mass=np.array([0.01, -0.02, 0.03]))
    moved = perturbed_target(target, Perturbation((0.004, -0.003), 30.0, 0.8, 1.25))

    def com(obj):
        T = np.asarray(obj.T_world_obj)
        return T[:3, :3] @ obj.center_of_mass + T[:3, 3]

    np.testing.assert_allclose(com(moved) - com(target), [0.004, -0.003, 0.0], atol=1e-12)
    R = np.asarray(moved.T_world_obj)[:3, :3] @ np.asarray(target.T_world_obj)[:3, :3].T
    np.testing.assert_allclose(R[:, 2], [0.0, 0.0, 1.0], atol=1e-12)  # no tilt: it still rests as placed
    assert np.degrees(np.arctan2(R[1, 0], R[0, 0])) == pytest.approx(30.0)
    assert moved.friction == pytest.approx(0.8 * target.friction)
    assert moved.torsional_friction == pytest.approx(0.8 * target.torsional_friction)
    assert moved.mass == pytest.approx(1.25 * target.mass)


def test_draws_stay_in_their_ranges_and_come_from_the_seed(box_scene):
    ranges = PerturbationRanges()
    draws = draw_trials(box_scene, 20, np.random.default_rng(7), ranges)
    for perturbation, _ in draws:
        assert np.all(np.abs(perturbation.shift_m) <= 0.005) and abs(perturbation.turn_deg) <= 5.0
        assert 0.7 <= perturbation.friction_scale <= 1.0 and 1.0 <= perturbation.mass_scale <= 1.5
    again = draw_trials(box_scene, 20, np.random.default_rng(7), ranges)
    assert [p for p, _ in again] == [p for p, _ in draws]


def test_a_draw_into_an_obstacle_is_drawn_again(box_scene):
    # a wall touching the box's +x face: every shift towards it would sink the box into the wall
    table = box_scene.obstacles[0]
    T_wall = np.eye(4)
    T_wall[:3, 3] = np.asarray(box_scene.target.T_world_obj)[:3, 3] + [0.025 + 0.005, 0.0, 0.0]
    import trimesh

    from graspplan.scene.objects import Primitive

    wall = dataclasses.replace(table, name="wall", mesh=trimesh.creation.box(extents=(0.01, 0.3, 0.3)),
                               primitive=Primitive("box", (0.01, 0.3, 0.3)), T_world_obj=T_wall)
    scene = dataclasses.replace(box_scene, obstacles=(table, wall))
    draws = draw_trials(scene, 10, np.random.default_rng(0), PerturbationRanges())
    assert all(penetration_depth(target, wall) <= 1e-3 for _, target in draws)
    squeezed = dataclasses.replace(scene, obstacles=(table, dataclasses.replace(
        wall, T_world_obj=np.asarray(box_scene.target.T_world_obj))))  # the wall through the box
    with pytest.raises(InputError, match="trials: no perturbed placement of 'box' clear of the obstacles"):
        draw_trials(squeezed, 1, np.random.default_rng(0), PerturbationRanges())


def test_bad_ranges_are_refused():
    with pytest.raises(InputError, match="PerturbationRanges: mass_scale"):
        PerturbationRanges(mass_scale=(1.5, 1.0))
    with pytest.raises(InputError, match="PerturbationRanges: max_shift_m"):
        PerturbationRanges(max_shift_m=-0.001)
