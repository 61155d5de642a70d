"""Run motion-planning queries with MPlib; executed by MPlib's own venv, driven by bench_planners.py.

MPlib pins numpy < 2, so it cannot live in graspplan's environment: ``bench_planners.py`` creates a
virtual environment with ``pip install mplib`` and runs this script there, one process per scene.
It imports nothing of graspplan.

Protocol: one JSON request on stdin, one JSON response as the last line of stdout.

Request keys:
    urdf, srdf: robot description files (collision meshes already convex).
    move_group: the end-effector link MPlib plans for.
    joint_names: the full joint order queries use (n_dof); MPlib's model is built in that order.
    T_world_base: (4, 4) robot base pose.
    objects: obstacles, each {name, kind: box|sphere|cylinder|capsule|mesh, params (full box
        extents / radius / radius and length along z, m), vertices (k, 3) and faces (f, 3) for a
        mesh (object frame), T_world_obj (4, 4)}.
    queries: each {start, goal}: full joint vectors (n_dof,), rad / m.
    probes: full joint vectors (k, n_dof) whose collision verdicts are wanted (model agreement).
    time_limit: planning budget per query, s. rrt_range: RRTConnect step, rad (0: OMPL's default).
    velocity_limits, acceleration_limits: of the move group (for MPlib's own TOPP timing).

Response: {mplib_version, move_group_joints, probe_colliding (k,), results: [{status, plan_s,
    path (m, n_move) rad, start_colliding, goal_colliding, topp_ms}]}; plan_s is the wall time of MPlib's OMPL planner
    call alone (RRTConnect plus its path simplification), measured here, after the model is built.
"""

from __future__ import annotations

import contextlib
import json
import sys
import time

import numpy as np


def _geometry(fcl, spec: dict):
    kind, params = spec["kind"], spec.get("params", [])
    if kind == "box":
        return fcl.Box(*params)
    if kind == "sphere":
        return fcl.Sphere(params[0])
    if kind == "cylinder":
        return fcl.Cylinder(params[0], params[1])
    if kind == "capsule":
        return fcl.Capsule(params[0], params[1])
    if kind == "mesh":
        vertices = np.asarray(spec["vertices"], dtype=float)
        faces = np.asarray(spec["faces"], dtype=np.int32)
        bvh = fcl.BVHModel()
        bvh.begin_model(len(faces), len(vertices))
        bvh.add_sub_model(list(vertices), list(faces))
        bvh.end_model()
        return bvh
    raise ValueError(f"object {spec['name']!r}: unknown kind {kind!r}")


def _colliding(planner, q: np.ndarray) -> bool:
    planner.robot.set_qpos(q, True)
    return bool(planner.planning_world.is_state_colliding())


def run(request: dict) -> dict:
    import mplib
    from mplib.collision_detection import fcl
    from mplib.pymp import Pose

    objects = [
        fcl.FCLObject(o["name"], Pose(np.asarray(o["T_world_obj"], dtype=float)),
                      [fcl.CollisionObject(_geometry(fcl, o))], [Pose()])
        for o in request["objects"]
    ]
    joint_names = list(request["joint_names"])
    # MPlib prints while loading (SRDF notes); keep stdout for the one JSON line.
    with contextlib.redirect_stdout(sys.stderr):
        planner = mplib.Planner(
            urdf=request["urdf"], srdf=request["srdf"], move_group=request["move_group"], use_convex=True,
            user_joint_names=joint_names, joint_vel_limits=request["velocity_limits"],
            joint_acc_limits=request["acceleration_limits"], objects=objects,
        )
        planner.robot.set_base_pose(Pose(np.asarray(request["T_world_base"], dtype=float)))
    if list(planner.user_joint_names) != joint_names:
        raise ValueError(f"MPlib joint order {planner.user_joint_names} differs from {joint_names}")
    move = np.asarray(planner.move_group_joint_indices, dtype=int)
    probe_colliding = [_colliding(planner, np.asarray(q, dtype=float)) for q in request.get("probes", [])]

    results = []
    for query in request["queries"]:
        start = np.asarray(query["start"], dtype=float)
        goal = np.asarray(query["goal"], dtype=float)
        goal_colliding = _colliding(planner, goal)
        # The start last: joints outside the move group (the fingers) keep the model's current values.
        start_colliding = _colliding(planner, start)
        with contextlib.redirect_stdout(sys.stderr):
            t0 = time.perf_counter()
            status, path = planner.planner.plan(start[move], [goal[move]], time=float(request["time_limit"]),
                                                range=float(request["rrt_range"]), simplify=True)
            plan_s = time.perf_counter() - t0
        solved = status.startswith("Exact solution")
        topp_ms = None
        if solved:
            with contextlib.redirect_stdout(sys.stderr):
                t0 = time.perf_counter()
                planner.TOPP(np.asarray(path), 0.001)
                topp_ms = (time.perf_counter() - t0) * 1e3
        results.append({
            "status": "solved" if solved else status,
            "plan_s": plan_s,
            "path": np.asarray(path).tolist() if solved else [],
            "start_colliding": start_colliding,
            "goal_colliding": goal_colliding,
            "topp_ms": topp_ms,
        })
    return {
        "mplib_version": getattr(mplib, "__version__", "unknown"),
        "move_group_joints": [joint_names[i] for i in move],
        "probe_colliding": probe_colliding,
        "results": results,
    }


def main() -> int:
    request = json.loads(sys.stdin.read())
    print(json.dumps(run(request)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
