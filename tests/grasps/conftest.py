import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from graspplan.grasps.grasp_set import GraspSet

# The synthetic sets' tcp in the palm frame: turned a quarter turn about z, 0.1 m along z and 0.02 m
# along y, so that palm and tcp frames neither coincide nor commute with the grasps' palm poses.
P_PALM_TCP = np.array([0.0, 0.02, 0.1])
R_PALM_TCP = Rotation.from_euler("z", 90, degrees=True).as_matrix()


def synthetic_grasp_set(n: int = 3, key: str = "k", seed: int = 0) -> GraspSet:
    """A small hand-made grasp set (no synthesis), contacts 2 + i for grasp i, palm poses turned
    and placed at random."""
    rng = np.random.default_rng(seed)
    counts = np.array([2 + i % 3 for i in range(n)], dtype=np.int64)
    m = int(counts.sum())
    T = np.tile(np.eye(4), (n, 1, 1))
    T[:, :3, :3] = Rotation.random(n, random_state=rng).as_matrix().reshape(n, 3, 3)
    T[:, :3, 3] = rng.normal(size=(n, 3))
    T_palm_tcp = np.eye(4)
    T_palm_tcp[:3, :3], T_palm_tcp[:3, 3] = R_PALM_TCP, P_PALM_TCP
    return GraspSet(
        hand_name="hand", robot_name="robot", T_palm_tcp=T_palm_tcp,
        preshape_names=("wide", "pinch"), link_names=("palm", "f1", "f2"),
        contact_model="point_friction", friction=0.5, torsional_friction=0.005,
        center_of_mass=np.array([0.0, 0.0, 0.01]), torque_scale=0.05, key=key, params={"seed": seed},
        n_hypotheses=10 * n, rejections=(("no_contact", 5),), reason="" if n else "nothing",
        T_obj_palm=T, u=rng.random((n, 4)), preshape=np.arange(n, dtype=np.int64) % 2,
        approach_obj=np.tile([0.0, 0.0, -1.0], (n, 1)), roll=rng.random(n), standoff=np.zeros(n),
        source=np.zeros(n, dtype=np.int64), hypothesis_index=np.arange(n, dtype=np.int64) * 3,
        force_closure=np.ones(n, dtype=bool), epsilon_l1=rng.random(n), volume=rng.random(n),
        min_singular_value=rng.random(n), isotropy=rng.random(n),
        contact_offsets=np.concatenate([[0], np.cumsum(counts)]).astype(np.int64),
        contact_p_obj=rng.normal(size=(m, 3)), contact_n_obj=rng.normal(size=(m, 3)),
        contact_link=rng.integers(0, 3, m),
    )


@pytest.fixture
def grasp_set():
    return synthetic_grasp_set()


@pytest.fixture
def make_grasp_set():
    return synthetic_grasp_set


MUG_PATH = "objects/mug_col.obj"
MUG_SCALE = 0.75  # as in envs/scenes/tabletop_clutter.yaml: body 6.2 cm across


@pytest.fixture(scope="session")
def barrett():
    from graspplan.robot import load_robot

    return load_robot("panda_barrett")


@pytest.fixture(scope="session")
def gripper():
    from graspplan.robot import load_robot

    return load_robot("panda_gripper")


@pytest.fixture(scope="session")
def mug_mesh():
    import pybullet_data
    import trimesh

    mesh = trimesh.load(f"{pybullet_data.getDataPath()}/{MUG_PATH}", force="mesh")
    return mesh.apply_scale(MUG_SCALE)


@pytest.fixture(scope="session")
def box_mesh():
    import trimesh

    return trimesh.creation.box(extents=(0.04, 0.04, 0.12))


def hand_points_obj(robot, u, T_obj_palm, samples=300):
    """Surface samples of every hand collision shape at (u, T_obj_palm), object frame, (k, 3)."""
    import trimesh

    hand = robot.hand
    T_obj_link = hand.link_transforms(u, T_obj_palm)
    rows = {name: i for i, name in enumerate(hand.link_names)}
    rng = np.random.default_rng(0)
    out = []
    for shape in robot.collision_shapes:
        if shape.link in rows:
            p, _ = trimesh.sample.sample_surface(shape.mesh, samples, seed=rng)
            p = np.vstack([p, shape.mesh.vertices])
            T = T_obj_link[rows[shape.link]] @ shape.T_link_shape
            out.append(p @ T[:3, :3].T + T[:3, 3])
    return np.vstack(out)


def max_penetration(mesh, points):
    """Deepest point of ``points`` inside ``mesh`` [m] (0 if none is inside)."""
    import trimesh

    inside = mesh.contains(points)
    if not inside.any():
        return 0.0
    return float(np.max(trimesh.proximity.signed_distance(mesh, points[inside])))


@pytest.fixture
def hand_points():
    return hand_points_obj


@pytest.fixture
def penetration():
    return max_penetration
