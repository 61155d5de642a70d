import time

import fcl
import numpy as np
import pytest
import trimesh

from graspplan.errors import SceneError
from graspplan.scene.acm import pair_collisions, random_configurations, shape_pairs
from graspplan.scene.pybullet_mirror import PybulletMirror

N_AGREEMENT = 2000
CONTACT_BAND_M = 2e-3


def _agreement_configurations(robot, rng, m):
    """Arm uniform within limits; half with a random hand (couplings kept), half with it open."""
    Q = random_configurations(robot, rng, m)
    Q[m // 2 :, robot.hand_indices] = robot.hand.expand(robot.hand.preshapes["open"])
    return Q


def test_fcl_agrees_with_pybullet(shipped_scene, scene_name, robot_name):
    scene = shipped_scene(scene_name, robot_name)
    world = scene.collision
    Q = _agreement_configurations(scene.robot, np.random.default_rng(7), N_AGREEMENT)
    fcl_verdict = world.in_collision_batch(Q)
    start = time.perf_counter()
    with PybulletMirror(world) as mirror:
        pybullet_verdict = np.array([mirror.in_collision(q) for q in Q])
        disagree = np.flatnonzero(fcl_verdict != pybullet_verdict)
        distances = np.array([mirror.min_distance(Q[i], 0.01) for i in disagree])
    print(f"{robot_name}/{scene_name}: pybullet reference took {time.perf_counter() - start:.1f} s")
    assert 0.02 < fcl_verdict.mean() < 0.98, "the sample must contain both verdicts"
    assert np.mean(fcl_verdict == pybullet_verdict) >= 0.995
    assert np.all(np.abs(distances) <= CONTACT_BAND_M), distances


def _fcl_on_every_pair(world, q):
    """The colliding pairs at q by fcl alone, every checked pair, no broad phase (the capsule
    pairs that the world decides without fcl included: fcl decides them here)."""
    moving, static = world._moving, world._static
    T = moving.world_poses(world.robot.link_transforms(q))
    found = set()
    request = fcl.CollisionRequest()
    for s, e in zip(*np.nonzero(world._env_mask)):
        if fcl.collide(moving.place(s, T[s]), static.fcl_objects[e], request, fcl.CollisionResult()):
            found.add((moving.links[s], static.objects[e].name))
    for i, j in world._self_pairs:
        a = moving.place(i, T[i])
        if fcl.collide(a, moving.place(j, T[j]), request, fcl.CollisionResult()):
            found.add((moving.links[i], moving.links[j]))
    return tuple(sorted(found))


def test_broad_phase_drops_no_colliding_pair(shipped_scene, robot_name):
    """The broad phase only culls: the verdicts and colliding pairs are fcl's on every checked pair."""
    scene = shipped_scene("shelf", robot_name)
    world = scene.collision
    Q = _agreement_configurations(scene.robot, np.random.default_rng(12), 300)
    reference = [_fcl_on_every_pair(world, q) for q in Q]
    assert [world.colliding_pairs(q) for q in Q] == reference
    np.testing.assert_array_equal(world.in_collision_batch(Q), [bool(r) for r in reference])
    assert 0.05 < np.mean([bool(r) for r in reference]) < 0.95


def test_batch_single_and_pairs_agree(tabletop):
    world = tabletop.collision
    Q = random_configurations(tabletop.robot, np.random.default_rng(3), 200)
    batch = world.in_collision_batch(Q)
    before = world.collision_checks
    single = np.array([world.in_collision(q) for q in Q])
    assert world.collision_checks - before == len(Q)
    np.testing.assert_array_equal(batch, single)
    pairs = [world.colliding_pairs(q) for q in Q[:60]]
    np.testing.assert_array_equal([bool(p) for p in pairs], batch[:60])
    names = set(tabletop.robot.link_names) | {o.name for o in tabletop.obstacles} | {tabletop.target.name}
    assert all(a in names and b in names for p in pairs for a, b in p)


def test_home_pose_is_free_and_distance_is_positive(shipped_scene, scene_name):
    scene = shipped_scene(scene_name, "panda_gripper")
    assert not scene.collision.in_collision(scene.q_start)
    assert scene.collision.distance(scene.q_start) > 0.01


def test_distance_agrees_with_pybullet(tabletop):
    world = tabletop.collision
    Q = random_configurations(tabletop.robot, np.random.default_rng(11), 40)
    cap = 0.08  # pybullet's query cost grows with its distance threshold
    compared = 0
    with PybulletMirror(world) as mirror:
        for q in Q:
            d_fcl = world.distance(q)
            d_pb = mirror.min_distance(q, cap, include_self=False)
            if d_pb <= 0.0:
                assert d_fcl <= 0.0
            elif d_pb < cap:
                assert d_fcl == pytest.approx(d_pb, abs=1e-3)
                compared += 1
            else:
                assert d_fcl >= cap - 1e-3
    assert compared >= 3


def test_clearance_worked_examples(tabletop):
    world = tabletop.collision
    # 0.3 m above the table's far corner region nothing else is near: clearance is the height
    points = np.array([[1.0, 0.5, 0.3], [1.0, 0.5, -0.02], [0.5, 0.0, 0.05]])
    clearance = world.clearance(points)
    assert clearance[0] == pytest.approx(0.3, abs=1e-6)
    assert clearance[1] == 0.0  # inside the table
    duck = next(o for o in tabletop.obstacles if o.name == "duck")
    # points well inside the duck (signed distance > 2 mm; the duck is a union of convex parts, so
    # a parity "contains" test is no oracle for points near where the parts overlap)
    rng = np.random.default_rng(3)
    lo, hi = duck.mesh_world.bounds
    candidates = rng.uniform(lo, hi, size=(400, 3))
    inside = candidates[trimesh.proximity.signed_distance(duck.mesh_world, candidates) > 2e-3][:5]
    assert len(inside) == 5
    np.testing.assert_array_equal(world.clearance(inside), 0.0)  # inside a mesh obstacle
    # the mug is the target, so a point inside it is not at clearance 0
    assert clearance[2] > 0.0


def test_clearance_matches_trimesh(tabletop):
    world = tabletop.collision
    rng = np.random.default_rng(5)
    points = rng.uniform([0.3, -0.25, 0.005], [0.8, 0.25, 0.15], size=(40, 3))
    per_obstacle = []
    for obj in tabletop.obstacles:
        mesh = obj.mesh_world
        _, d, _ = trimesh.proximity.closest_point(mesh, points)
        per_obstacle.append(np.where(mesh.contains(points), 0.0, d))
    reference = np.min(per_obstacle, axis=0)
    np.testing.assert_allclose(world.clearance(points), reference, atol=1e-6)
    # capped: min(clearance, cap), the same values below the cap
    cap = float(np.median(reference))
    np.testing.assert_array_equal(world.clearance(points, cap=cap), np.minimum(world.clearance(points), cap))


def test_capped_hand_distance_is_the_distance_up_to_the_cap(tabletop):
    world, hand = tabletop.collision, tabletop.hand
    for z in (0.02, 0.08, 0.3):  # the palm's tcp above the table, the mug beside it
        T_world_palm = _top_down_palm(hand, [0.7, 0.3, z])
        d = world.hand_distance(T_world_palm, hand.preshapes["open"])
        assert d > 0.0
        for cap in (0.5 * d, 2.0 * d):
            assert world.hand_distance(T_world_palm, hand.preshapes["open"], cap=cap) == min(d, cap)


def test_hand_distance_without_collision_tests_is_the_same_at_free_poses(tabletop):
    world, hand = tabletop.collision, tabletop.hand
    for z in (0.02, 0.08, 0.3):
        T_world_palm = _top_down_palm(hand, [0.7, 0.3, z])
        assert not world.hand_in_collision(T_world_palm, hand.preshapes["open"])
        d = world.hand_distance(T_world_palm, hand.preshapes["open"])
        assert world.hand_distance(T_world_palm, hand.preshapes["open"], free=True) == d
        assert world.hand_distance(T_world_palm, hand.preshapes["open"], cap=0.5 * d, free=True) == 0.5 * d


def test_floating_hand_matches_the_arm(shipped_scene, robot_name):
    scene = shipped_scene("tabletop_clutter", robot_name)
    world, robot, hand = scene.collision, scene.robot, scene.hand
    palm = robot.link_names.index(hand.palm_link)
    hand_links = set(hand.link_names)
    robot_links = set(robot.link_names)
    Q = random_configurations(robot, np.random.default_rng(2), 60)
    for q in Q:
        T_world_palm = robot.link_transforms(q)[palm]
        u = hand.contract(q[robot.hand_indices])
        expected = tuple(
            (a, b)
            for a, b in world.colliding_pairs(q)
            if a in hand_links and (b in hand_links or b not in robot_links)
        )
        assert world.hand_colliding_pairs(T_world_palm, u) == expected
        assert world.hand_in_collision(T_world_palm, u) == bool(expected)
    T_palms = robot.link_transforms_batch(Q)[:, palm]
    U = np.array([hand.contract(q[robot.hand_indices]) for q in Q])
    single = [world.hand_in_collision(T, u) for T, u in zip(T_palms, U)]
    np.testing.assert_array_equal(world.hand_in_collision_batch(T_palms, U), single)
    assert 0 < np.sum(single) < len(Q)


def _top_down_palm(hand, p_world_tcp):
    T_world_tcp = np.eye(4)
    T_world_tcp[:3, :3] = np.diag([1.0, -1.0, -1.0])  # approach (tcp z) pointing down
    T_world_tcp[:3, 3] = p_world_tcp
    return T_world_tcp @ np.linalg.inv(hand.T_palm_tcp)


def test_closing_allows_only_finger_target_contact(tabletop):
    world, hand = tabletop.collision, tabletop.hand
    u_closed = np.array([0.01])  # jaws 2 cm apart: inside the 6.2 cm mug
    T_world_palm = _top_down_palm(hand, [0.5, 0.0, 0.045])
    pairs = world.hand_colliding_pairs(T_world_palm, u_closed)
    assert pairs == (("panda_leftfinger", "mug"), ("panda_rightfinger", "mug"))
    with world.closing():
        assert not world.hand_in_collision(T_world_palm, u_closed)
        # closing does not excuse the fingers from the table
        T_low = _top_down_palm(hand, [0.5, 0.0, -0.005])
        assert ("panda_leftfinger", "table") in world.hand_colliding_pairs(T_low, u_closed)
        # nor the palm from the target
        T_deep = _top_down_palm(hand, [0.5, 0.0, 0.0])
        assert ("panda_hand", "mug") in world.hand_colliding_pairs(T_deep, u_closed)
    assert world.hand_in_collision(T_world_palm, u_closed)


def test_attached_object_moves_with_the_palm(tabletop):
    world, robot, hand = tabletop.collision, tabletop.robot, tabletop.hand
    q = tabletop.q_start.copy()
    q[robot.hand_indices] = hand.expand(np.array([0.01]))  # fingers inside the object once attached
    palm = robot.link_names.index(hand.palm_link)
    T_world_palm = robot.link_transforms(q)[palm]
    mug_centre = np.eye(4)
    mug_centre[:3, 3] = [0.0, 0.0, -0.035]  # mug origin is its bottom centre
    T_palm_obj = hand.T_palm_tcp @ mug_centre
    world.attach(T_palm_obj)
    try:
        assert world.attached
        assert not world.in_collision(q), world.colliding_pairs(q)  # the holding fingers are ignored
        # the attached mug is checked against the scene: hold it far below the hand, its bottom in
        # the table
        T_world_sunk = np.eye(4)
        T_world_sunk[:3, 3] = [0.9, 0.4, -0.02]
        world.attach(np.linalg.inv(T_world_palm) @ T_world_sunk)
        assert world.colliding_pairs(q) == (("mug", "table"),)
        # ... and against the arm: put it on panda_link4
        T_world_link4 = robot.link_transforms(q)[robot.link_names.index("panda_link4")]
        world.attach(np.linalg.inv(T_world_palm) @ T_world_link4)
        assert ("panda_link4", "mug") in world.colliding_pairs(q)
        world.attach(T_palm_obj)
    finally:
        world.detach(q)  # the mug stays where the hand held it
    try:
        assert ("panda_leftfinger", "mug") in world.colliding_pairs(q)
        np.testing.assert_allclose(world.T_world_target, T_world_palm @ T_palm_obj, atol=1e-12)
    finally:
        world.attach(T_palm_obj)
        world.detach()  # back to the start pose
    np.testing.assert_allclose(world.T_world_target, tabletop.target.T_world_obj)
    assert not world.in_collision(tabletop.q_start)


def test_bad_calls_are_scene_errors(tabletop):
    world = tabletop.collision
    with pytest.raises(SceneError, match="detach: no object is attached"):
        world.detach()
    with pytest.raises(SceneError, match=r"T_palm_obj: expected a finite \(4, 4\) transform"):
        world.attach(np.eye(3))
    with pytest.raises(SceneError, match=r"q: expected configurations of shape \(m, 9\)"):
        world.in_collision(np.zeros(7))
    with pytest.raises(SceneError, match="q: configurations must be finite"):
        world.in_collision(np.full(9, np.nan))
    with pytest.raises(SceneError, match="T_world_palm: expected finite"):
        world.hand_in_collision(np.full((4, 4), np.nan), np.array([0.02]))
    assert not world.attached


def test_acm(shipped_scene, robot_name):
    scene = shipped_scene("narrow_bin", robot_name)
    world, robot = scene.collision, scene.robot
    acm = world.acm
    for pair in robot.adjacent_links:
        if len(pair) == 2 and all(link in world._shapes.links for link in pair):
            assert acm.reasons[frozenset(pair)] == "adjacent"
    assert set(acm.reasons.values()) <= {"adjacent", "default", "always", "never"}
    # fresh samples: "never" pairs stay apart, and some checked self pair does collide
    shapes = world._shapes
    pairs = shape_pairs(shapes)
    Q = random_configurations(robot, np.random.default_rng(99), 1000)
    hits = pair_collisions(shapes, pairs, shapes.world_poses(robot.link_transforms_batch(Q)))
    keys = [frozenset((shapes.links[i], shapes.links[j])) for i, j in pairs]
    never = np.array([acm.reasons.get(k) == "never" for k in keys])
    checked = np.array([k not in acm.reasons for k in keys])
    assert not hits[:, never].any()
    assert hits[:, checked].any()


def test_acm_disk_cache_round_trip(tmp_path, monkeypatch):
    from graspplan.robot import load_robot
    from graspplan.scene import acm as acm_module
    from graspplan.scene.shapes import RobotShapes

    monkeypatch.setenv("GRASPPLAN_CACHE", str(tmp_path))
    monkeypatch.setattr(acm_module, "_CACHE", {})
    robot = load_robot("panda_gripper")
    shapes = RobotShapes.from_robot(robot)
    computed = acm_module.acm_for(robot, shapes)
    files = list((tmp_path / "acm").glob("panda_gripper-*.json"))
    assert len(files) == 1
    monkeypatch.setattr(acm_module, "_CACHE", {})
    monkeypatch.setattr(acm_module, "compute_acm", lambda *a, **k: pytest.fail("should have been read from disk"))
    assert acm_module.acm_for(robot, shapes).reasons == computed.reasons
    # a corrupt file is ignored and recomputed
    files[0].write_text("{not json")
    monkeypatch.setattr(acm_module, "_CACHE", {})
    monkeypatch.setattr(acm_module, "compute_acm", lambda *a, **k: computed)
    assert acm_module.acm_for(robot, shapes) is computed
