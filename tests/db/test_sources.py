"""Pool sources: the generated benchmark's pools at the database's scale rule, splits kept apart."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from graspplan.db.build import build_one, plan_jobs
from graspplan.db.sources import pool_sources, pool_width
from graspplan.errors import InputError, SceneError
from graspplan.scene import pools

from .conftest import FAST, HAND


def test_the_width_is_the_middle_of_the_generators_range_for_the_narrowest_hand():
    from graspplan.robot import load_robot
    from graspplan.robot.aperture import widest_aperture
    from graspplan.scene.generate import WIDTH_FRACTION

    gripper = widest_aperture(load_robot("panda_gripper")).width_m
    barrett = widest_aperture(load_robot("panda_barrett")).width_m
    middle = 0.5 * (WIDTH_FRACTION[0] + WIDTH_FRACTION[1])
    assert pool_width(["panda_gripper"]) == pytest.approx(middle * gripper)
    both = pool_width(["panda_barrett", "panda_gripper"])
    assert both == pytest.approx(middle * min(gripper, barrett))
    assert both == pool_width(["panda_gripper", "panda_barrett"])


def test_primitives_are_scaled_to_the_width_computed_from_their_own_dimensions():
    width = pool_width([HAND])
    sources = pool_sources("primitives", "development", [HAND])
    assert len(sources) == pools.PRIMITIVES_PER_KIND * 3 + 1
    assert len({s.digest for s in sources}) == len(sources)  # every entry its own shape
    for source in sources:
        kind, params = source.primitive
        # the smallest width of a box is its smallest side, of a short cylinder its height: exactly;
        # of a capsule, a sphere or a long cylinder the diameter, less the faceting of the mesh
        # measured (its polygon's cos(pi / n): under 3%)
        if kind == "box" or (kind == "cylinder" and params[1] < 2.0 * params[0]):
            smallest = min(params) if kind == "box" else params[1]
            assert source.scale * smallest == pytest.approx(width, rel=1e-6), source.source
        else:
            assert 0.97 * source.scale * 2.0 * params[0] <= width <= source.scale * 2.0 * params[0], source.source
        mesh = source.load()
        assert np.min(mesh.extents) == pytest.approx(width, rel=0.02), source.source


def test_splits_are_kept_apart_and_an_unusable_mesh_is_left_to_its_task():
    development = pool_sources("random_urdfs", "development", [HAND], limit=122)
    assert [s.source for s in development[:2]] == ["random_urdfs/000", "random_urdfs/001"]
    evaluation = pool_sources("random_urdfs", "evaluation", [HAND], limit=3)
    assert [s.source for s in evaluation] == ["random_urdfs/500", "random_urdfs/501", "random_urdfs/502"]
    named = pool_sources("named", "development", [HAND])
    assert named == []  # the named meshes are evaluation objects only
    # random_urdfs/121 has no usable mesh (the pools document a few): it keeps scale 1 and its
    # build task records why, as a scene naming it would fail
    bad = next(s for s in development if s.source == "random_urdfs/121")
    assert bad.scale == 1.0
    [job] = plan_jobs([bad], [HAND], FAST)
    result = build_one(job)
    assert result.grasp_set is None and result.reason
    with pytest.raises(SceneError) as info:
        pools.get_entry("random_urdfs/121").mesh()
    assert result.reason == str(info.value)
    assert pools.min_width(development[0].load()) == pytest.approx(pool_width([HAND]), rel=1e-6)


def test_unknown_pools_and_splits_are_refused_with_the_known_ones():
    with pytest.raises(InputError, match="random_urdfs, named, primitives") as info:
        pool_sources("random_shapes", None, [HAND])
    assert "--pool" in str(info.value)
    with pytest.raises(InputError, match="development, evaluation"):
        pool_sources("named", "test", [HAND])


def test_the_cli_refuses_an_unknown_pool_in_one_line(tmp_path):
    done = subprocess.run([sys.executable, "-m", "graspplan.cli", "db", "build", "--pool", "no_such_pool", "--hands",
                           HAND, "--db", str(tmp_path / "g.db"), "--no-progress"], capture_output=True, text=True,
                          timeout=120)
    assert done.returncode == 2
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and "no_such_pool" in lines[0] and "--pool" in lines[0]
    assert not (tmp_path / "g.db").exists()
