import numpy as np
import pytest

from graspplan.grasps.grasp_set import GraspSet


def synthetic_grasp_set(n: int = 3, key: str = "k", seed: int = 0) -> GraspSet:
    """A small hand-made grasp set (no synthesis), contacts 2 + i for grasp i."""
    rng = np.random.default_rng(seed)
    counts = np.array([2 + i % 3 for i in range(n)], dtype=np.int64)
    m = int(counts.sum())
    T = np.tile(np.eye(4), (n, 1, 1))
    T[:, :3, 3] = rng.normal(size=(n, 3))
    T_palm_tcp = np.eye(4)
    T_palm_tcp[2, 3] = 0.1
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
