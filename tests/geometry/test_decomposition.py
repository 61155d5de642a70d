"""Convex decomposition shared by the physics worlds: hollows kept, convex parts left alone, cached."""

from types import SimpleNamespace

import numpy as np
import pytest
import trimesh
from scipy.spatial import ConvexHull

from graspplan.geometry import DecompositionParams, convex_parts


def u_mesh(width=0.08, height=0.06, wall=0.02, base=0.02, depth=0.03) -> trimesh.Trimesh:
    """A U-shaped prism [m]: two walls on a base, open between the walls (a slot 4 cm wide)."""
    w, h, t, b = width / 2, height, wall, base
    outline = np.array([(-w, 0), (w, 0), (w, h), (w - t, h), (w - t, b), (-w + t, b), (-w + t, h), (-w, h)])
    triangles = np.array([(0, 1, 4), (0, 4, 5), (1, 2, 3), (1, 3, 4), (0, 5, 6), (0, 6, 7)])
    return trimesh.creation.extrude_triangulation(outline, triangles, depth)


def inside_any(parts, points, tol=1e-6) -> np.ndarray:
    """(m,) whether each point lies in at least one convex part."""
    inside = np.zeros(len(points), dtype=bool)
    for part in parts:
        eq = ConvexHull(part.vertices).equations
        inside |= np.all(points @ eq[:, :3].T + eq[:, 3] <= tol, axis=1)
    return inside


@pytest.fixture
def no_coacd(monkeypatch):
    import coacd

    def refuse(*args, **kwargs):
        raise AssertionError("CoACD was run")

    monkeypatch.setattr(coacd, "run_coacd", refuse)


@pytest.fixture(scope="module")
def u_parts(tmp_path_factory):
    cache = tmp_path_factory.mktemp("decompositions")
    return u_mesh(), convex_parts(u_mesh(), cache_dir=cache), cache


def test_a_convex_mesh_is_its_hull_without_a_decomposition(no_coacd, tmp_path):
    box = trimesh.creation.box([0.05, 0.03, 0.02])
    (part,) = convex_parts(box, cache_dir=tmp_path)
    assert part.volume == pytest.approx(box.volume)
    assert not any(tmp_path.rglob("*.npz"))


def test_a_mesh_in_pieces_is_one_hull_per_piece_even_when_a_piece_is_concave(no_coacd, tmp_path):
    a, b = u_mesh(), trimesh.creation.icosphere(radius=0.01)
    b.apply_translation([0.2, 0.0, 0.0])
    parts = convex_parts(trimesh.util.concatenate([a, b]), cache_dir=tmp_path)  # as shipped, decomposed
    assert sorted(p.volume for p in parts) == pytest.approx(sorted([a.convex_hull.volume, b.volume]))


def test_a_concave_mesh_keeps_its_hollow(u_parts):
    mesh, parts, _ = u_parts
    assert len(parts) >= 2 and all(p.is_convex for p in parts)
    rng = np.random.default_rng(0)
    # points of the solid walls and base are covered ...
    walls = rng.uniform([-0.04, 0.0, 0.0], [-0.02, 0.06, 0.03], size=(500, 3))
    base = rng.uniform([-0.04, 0.0, 0.0], [0.04, 0.02, 0.03], size=(500, 3))
    assert inside_any(parts, np.vstack([walls, base]), tol=2e-3).mean() > 0.99
    # ... the slot between the walls, inside the convex hull, is not
    slot = rng.uniform([-0.015, 0.025, 0.003], [0.015, 0.06, 0.027], size=(500, 3))
    assert inside_any([mesh.convex_hull], slot).all()
    assert inside_any(parts, slot, tol=-2e-3).mean() < 0.05
    total = sum(p.volume for p in parts)
    assert total < 1.15 * mesh.volume < mesh.convex_hull.volume


def test_a_decomposition_is_read_back_from_the_disk_cache(u_parts, no_coacd):
    _, parts, cache = u_parts
    again = convex_parts(u_mesh(), cache_dir=cache)  # a new mesh object: not the memory cache
    assert len(again) == len(parts)
    for a, b in zip(parts, again):
        np.testing.assert_allclose(a.vertices, b.vertices)
        np.testing.assert_array_equal(a.faces, b.faces)


def test_mujoco_geoms_are_the_shared_parts(u_parts):
    from graspplan.sim.mjcf import object_shapes

    mesh, parts, cache = u_parts
    shapes = object_shapes(SimpleNamespace(primitive=None, mesh=mesh))
    assert len(shapes) == len(convex_parts(mesh, cache_dir=cache))
    assert sum(s.mesh.volume for s in shapes) == pytest.approx(sum(p.volume for p in parts))


@pytest.mark.parametrize("field,value", [("concavity_ratio", 1.0), ("threshold", 0.0), ("max_parts", 0)])
def test_params_are_validated(field, value):
    with pytest.raises(ValueError, match=field):
        DecompositionParams(**{field: value})


def test_the_simulated_mesh_is_the_parts_and_gives_them_back(u_parts, no_coacd):
    from graspplan.geometry import simulated_mesh

    mesh, parts, cache = u_parts
    simulated = simulated_mesh(u_mesh(), cache_dir=cache)
    assert simulated.is_watertight and not simulated.is_convex
    assert simulated.volume == pytest.approx(sum(p.volume for p in parts))
    pieces = simulated.split(only_watertight=False)  # as a physics world would take it apart
    assert sorted(p.volume for p in pieces) == pytest.approx(sorted(p.volume for p in parts))
    again = convex_parts(simulated, cache_dir=cache)
    assert sorted(p.volume for p in again) == pytest.approx(sorted(p.volume for p in parts))
    # a point outside is as far from the simulated mesh as from the nearest part's solid
    rng = np.random.default_rng(1)
    points = rng.uniform(mesh.bounds[0] - 0.02, mesh.bounds[1] + 0.02, size=(300, 3))
    points = points[~inside_any(parts, points, tol=1e-9)]
    _, d_mesh, _ = trimesh.proximity.closest_point(simulated, points)
    d_parts = np.min([trimesh.proximity.closest_point(p, points)[1] for p in parts], axis=0)
    assert np.allclose(d_mesh, d_parts, atol=1e-9)


def test_the_simulated_mesh_of_a_convex_mesh_is_its_hull(no_coacd, tmp_path):
    from graspplan.geometry import simulated_mesh

    box = trimesh.creation.box([0.05, 0.03, 0.02])
    simulated = simulated_mesh(box, cache_dir=tmp_path)
    assert simulated.is_convex and simulated.volume == pytest.approx(box.volume)
