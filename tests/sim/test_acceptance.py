"""Grasp acceptance that predicts physical holding: HandGraspEvaluator's load check (the finger
forces and the efforts they take) against Coulomb friction and against pybullet."""

from __future__ import annotations

import numpy as np
import pytest

from graspplan.planning.scene_problem import problem_from_scene
from graspplan.robot.hand import HandContact
from graspplan.scene import load_scene

MUG_SCENE = "envs/scenes/tabletop_clutter.yaml"


@pytest.fixture(scope="module")
def mug():
    from pathlib import Path

    scene = load_scene(Path(__file__).parents[2] / MUG_SCENE, robot="panda_barrett")
    evaluator = problem_from_scene(scene, preshape="spherical", lift=False).evaluator
    return scene, evaluator


def _on_mug(scene, p_obj: np.ndarray) -> np.ndarray:
    """The mug surface point (world frame) nearest to p_obj (object frame)."""
    import trimesh

    T = np.asarray(scene.target.T_world_obj)
    p_world = T[:3, :3] @ p_obj + T[:3, 3]
    return trimesh.proximity.closest_point(scene.target.mesh_world, p_world[None])[0][0]


def _contact(scene, p_obj, finger="f1"):
    p = _on_mug(scene, np.asarray(p_obj, dtype=float))
    centre = np.asarray(scene.target.T_world_obj)[:3, 3]
    inward = centre - p
    inward[2] = 0.0
    return HandContact(position=p, normal=inward / np.linalg.norm(inward), link=f"bh_{finger}_dist", finger=finger)


def test_load_check_matches_coulomb_friction(mug):
    """Three horizontal contacts 120 deg apart hold load_factor x m g with normal forces of
    load_factor m g / (3 mu') each (friction alone carries the weight), where mu' = (1 - margin) mu
    is the friction the forces are planned with (the evaluator's friction margin).

    The grasp-force problem of the load check alone, every joint under position control
    (``squeezing=None``): the contacts are placed on the mug with the hand's links elsewhere (palm
    at the origin), so no squeezing actuator's closing direction pushes them, as the evaluator's
    shared squeeze (which follows the physics verdict's fingers) requires."""
    from graspplan.grasps.finger_forces import finger_forces

    scene, evaluator = mug
    contacts = [_contact(scene, [np.cos(a) * 0.031, np.sin(a) * 0.031, 0.035], f)
                for a, f in zip(np.radians([0.0, 120.0, 240.0]), ("f1", "f2", "f3"))]
    target = scene.target
    grasp_contacts = [c.to_grasp_contact("point_friction", friction=target.friction) for c in contacts]
    planned_friction = (1.0 - evaluator.friction_margin) * target.friction
    needed = evaluator.load_factor * 9.81 * target.mass / (3 * planned_friction)
    assert needed > evaluator.squeeze  # the squeeze does not decide here
    u = np.asarray(scene.hand.preshapes["spherical"], dtype=float)
    com = np.asarray(target.T_world_obj)[:3, :3] @ target.center_of_mass + np.asarray(target.T_world_obj)[:3, 3]
    weight = np.array([0.0, 0.0, -evaluator.load_factor * 9.81 * target.mass, 0.0, 0.0, 0.0])
    forces = finger_forces(scene.hand, u, np.eye(4), contacts, grasp_contacts, weight, center_of_mass=com,
                           squeeze=evaluator.squeeze, effort_limits=evaluator.effort_limits,
                           friction_scale=1.0 - evaluator.friction_margin)
    assert forces.feasible
    normal = np.sum(forces.contact_forces * forces.normals, axis=1)
    # the LP's inscribed 8-edge cone may be up to cos(pi/8) narrower than the true cone
    assert np.all(normal >= needed * (1 - 1e-6)) and np.all(normal <= needed / np.cos(np.pi / 8) * (1 + 1e-6))


@pytest.mark.parametrize("factor", [2.0, 0.5])
def test_load_check_agrees_with_physics_on_a_side_grasp_of_a_box(box_scene, factor):
    """The jaws can squeeze the box with ``factor`` times the effort that holding its weight with the
    friction margin takes (the finger forces' actuator effort): the evaluator accepts the grasp
    exactly when pybullet holds it (below the margin's effort it falls back to the full friction's
    m g / (2 mu), which 0.5x of the margin's effort is short of)."""
    from graspplan.sim import validate_grasp

    from .conftest import side_grasp_trajectory

    evaluator = problem_from_scene(box_scene, preshape="open", lift=False, load_factor=1.0, squeeze=0.0,
                                   load_directions="gravity").evaluator
    target = box_scene.target
    centre = np.asarray(target.T_world_obj)[:3, 3]
    contacts = [HandContact(position=centre + [0.0, side * 0.025, 0.0], normal=np.array([0.0, -side, 0.0]),
                            link=link, finger=finger)
                for side, link, finger in ((1.0, "panda_leftfinger", "left"), (-1.0, "panda_rightfinger", "right"))]
    grasp_contacts = [c.to_grasp_contact(evaluator.contact_model, friction=target.friction,
                                         torsional_friction=target.torsional_friction) for c in contacts]
    needed = evaluator.finger_forces(contacts, grasp_contacts, np.zeros(1), np.eye(4))
    # two jaws on one actuator: the effort is a jaw's force, here m g / (2 mu') with the planned
    # friction mu' = (1 - margin) mu (the soft-finger LP may trade some of it for torsion)
    planned_friction = (1.0 - evaluator.friction_margin) * target.friction
    assert needed.actuator_efforts[0] == pytest.approx(target.mass * 9.81 / (2 * planned_friction), rel=0.1)
    evaluator.effort_limits = np.array([factor * needed.actuator_efforts[0]])
    accepted = evaluator.finger_forces(contacts, grasp_contacts, np.zeros(1), np.eye(4)).within_limits
    verdict = validate_grasp(box_scene, side_grasp_trajectory(box_scene),
                             squeeze_effort=np.array([factor * needed.actuator_efforts[0]]))
    assert accepted is (factor > 1.0)
    assert verdict.success is accepted, verdict.reason
