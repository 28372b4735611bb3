#!/usr/bin/env python3
"""One measurement behind a dependency choice: coal (pinocchio's FCL fork, what the exact checker uses) against
python-fcl on the exact checker's own work: the UR5's link meshes (OBBRSS BVHs) against boxes and against each
other, at the link poses of random configurations.

    .venv/bin/pip install python-fcl==0.7.0.11    # not a dependency: only for this measurement
    .venv/bin/python scripts/measure_coal_vs_fcl.py [--states 2000] [--seed 0]

Prints per-call times (median of 5 repetitions) and whether the two libraries agree on every answer.
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np


def main() -> int:
    import coal
    import fcl

    from vistamp_ros.collision.exact import ExactChecker
    from vistamp_ros.robot.kinematics import link_poses
    from vistamp_ros.robot.model import load_robot
    from vistamp_ros.scene.loader import load_scene

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--states", type=int, default=2000)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()

    robot, scene = load_robot("ur5_fixed"), load_scene("ur5_cell")
    checker = ExactChecker(robot, scene)
    rng = np.random.default_rng(args.seed)
    Q = robot.sample(rng, args.states)
    poses = np.stack([link_poses(robot, q) for q in Q])  # (S, L, 4, 4)
    links = [k for k, g in enumerate(checker.link_geoms) if g is not None]
    boxes = [(np.asarray(lo, float), np.asarray(hi, float)) for lo, hi in scene.boxes]
    pairs = [tuple(p) for p in np.asarray(robot.self_collision_pairs).reshape(-1, 2)]

    fcl_links = {}
    for k in links:
        v, f = (np.asarray(a) for a in robot.link_meshes[k])
        m = fcl.BVHModel()
        m.beginModel(len(v), len(f))
        m.addSubModel(v.astype(np.float64), f.astype(np.int32))
        m.endModel()
        fcl_links[k] = m
    fcl_boxes = [(fcl.Box(*(hi - lo)), 0.5 * (lo + hi)) for lo, hi in boxes]

    creq, cres = coal.CollisionRequest(), coal.CollisionResult()
    freq = fcl.CollisionRequest()

    # As the exact checker calls them: one reusable transform / collision object per side, set per call.
    ta, tb = coal.Transform3s(), coal.Transform3s()
    box_tf = [coal.Transform3s(np.eye(3), 0.5 * (lo + hi)) for lo, hi in boxes]
    fa = {k: fcl.CollisionObject(fcl_links[k], fcl.Transform()) for k in links}
    fb = {k: fcl.CollisionObject(fcl_links[k], fcl.Transform()) for k in links}
    f_boxes = [fcl.CollisionObject(geom, fcl.Transform(centre)) for geom, centre in fcl_boxes]

    def run_coal():
        out = []
        for P in poses:
            for k in links:
                ta.setRotation(np.ascontiguousarray(P[k][:3, :3]))
                ta.setTranslation(np.ascontiguousarray(P[k][:3, 3]))
                for o in range(len(boxes)):
                    cres.clear()
                    out.append(coal.collide(checker.link_geoms[k], ta, checker.obj_geoms[o], box_tf[o], creq, cres))
            for a, b in pairs:
                ta.setRotation(np.ascontiguousarray(P[a][:3, :3]))
                ta.setTranslation(np.ascontiguousarray(P[a][:3, 3]))
                tb.setRotation(np.ascontiguousarray(P[b][:3, :3]))
                tb.setTranslation(np.ascontiguousarray(P[b][:3, 3]))
                cres.clear()
                out.append(coal.collide(checker.link_geoms[a], ta, checker.link_geoms[b], tb, creq, cres))
        return out

    def run_fcl():
        out = []
        for P in poses:
            for k in links:
                oa = fa[k]
                oa.setRotation(P[k][:3, :3])
                oa.setTranslation(P[k][:3, 3])
                for ob in f_boxes:
                    out.append(fcl.collide(oa, ob, freq, fcl.CollisionResult()) > 0)
            for a, b in pairs:
                oa, ob = fa[a], fb[b]
                oa.setRotation(P[a][:3, :3])
                oa.setTranslation(P[a][:3, 3])
                ob.setRotation(P[b][:3, :3])
                ob.setTranslation(P[b][:3, 3])
                out.append(fcl.collide(oa, ob, freq, fcl.CollisionResult()) > 0)
        return out

    def timed(fn):
        times, result = [], None
        for _ in range(5):
            t0 = time.perf_counter()
            result = fn()
            times.append(time.perf_counter() - t0)
        return float(np.median(times)), result

    t_coal, r_coal = timed(run_coal)
    t_fcl, r_fcl = timed(run_fcl)
    n = len(r_coal)
    report = {
        "states": args.states, "calls": n, "collisions_coal": int(sum(r_coal)), "collisions_fcl": int(sum(r_fcl)),
        "disagreements": int(sum(a != b for a, b in zip(r_coal, r_fcl))),
        "us_per_call_coal": 1e6 * t_coal / n, "us_per_call_fcl": 1e6 * t_fcl / n,
        "coal_version": coal.__version__ if hasattr(coal, "__version__") else "?",
    }
    print(json.dumps(report, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
