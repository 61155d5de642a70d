import numpy as np
import pytest
import trimesh

from graspplan.scene.shapes import RobotShapes, point_segment_distance


@pytest.mark.parametrize("robot_name", ["panda_gripper", "panda_barrett"])
def test_bounds_enclose_every_shape(robot_name):
    from graspplan.robot import load_robot

    robot = load_robot(robot_name)
    shapes = RobotShapes.from_robot(robot)
    rng = np.random.default_rng(1)
    for i, shape in enumerate(robot.collision_shapes):
        mesh = shape.mesh
        surface, _ = trimesh.sample.sample_surface(mesh, 500, seed=rng)
        points = np.vstack([mesh.vertices, surface])
        to_capsule = point_segment_distance(points, shapes.capsule_a[i], shapes.capsule_b[i])
        assert np.all(to_capsule <= shapes.capsule_radius[i]), shape.link
        to_centre = np.linalg.norm(points - shapes.centre_shape[i], axis=1)
        assert np.all(to_centre <= shapes.radius[i]), shape.link
