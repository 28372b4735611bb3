"""vistamp-objects: add, move, remove and list the planner's runtime collision objects from the shell.

    vistamp-objects add crate --box 0.3 0.2 0.25 --at 0.6 -0.3 0.875 [--yaw 0.3] [--frame world]
    vistamp-objects add can --cylinder 0.2 0.04 --at 0.4 0.3 0.85          # height, radius
    vistamp-objects add ball --sphere 0.05 --at 0.5 0 1.0
    vistamp-objects move crate --at 0.7 -0.3 0.875
    vistamp-objects remove crate          (remove --all: every runtime object)
    vistamp-objects list [--json]

Calls /vistamp/apply_collision_objects (vistamp_msgs/srv/ApplyCollisionObjects) or
/vistamp/get_collision_objects and prints the answer. Exit code 0 on success, 1 when the planner refused the change
(the reason is printed), 3 when the service does not answer, 2 for bad arguments.
"""

from __future__ import annotations

import argparse
import json
import sys

import numpy as np

APPLY, GET = "/vistamp/apply_collision_objects", "/vistamp/get_collision_objects"


def build_change(args):
    """The CollisionObject message of an add / move / remove command."""
    from vistamp_msgs.msg import CollisionObject

    from vistamp_ros.ros.collision_objects import matrix_to_pose, object_to_msg
    from vistamp_ros.scene.objects import ADD, MOVE, REMOVE, CollisionObject as Obj, Shape, pose_at

    if args.command == "remove":
        if bool(args.all) == bool(args.id):
            raise ValueError("remove needs an object id or --all")
        return CollisionObject(id="" if args.all else args.id, operation=bytes([REMOVE]))
    pose = pose_at(args.at, args.yaw)
    if args.command == "move":
        msg = CollisionObject(id=args.id, operation=bytes([MOVE]))
        msg.header.frame_id = args.frame
        msg.pose = matrix_to_pose(pose)
        return msg
    given = [(k, v) for k, v in (("box", args.box), ("sphere", args.sphere), ("cylinder", args.cylinder)) if v]
    if len(given) != 1:
        raise ValueError("add needs exactly one of --box X Y Z, --sphere R, --cylinder H R")
    kind, dims = given[0]
    return object_to_msg(Obj(args.id, (Shape(kind, tuple(dims)),), pose), CollisionObject, args.frame, operation=ADD)


def main(argv=None) -> int:
    from vistamp_ros.ros.call import call_once

    ap = argparse.ArgumentParser(prog="vistamp-objects",
                                 description="Change or list the planner's runtime collision objects.")
    sub = ap.add_subparsers(dest="command", required=True)
    for name in ("add", "move"):
        p = sub.add_parser(name, help=f"{name} an object")
        p.add_argument("id")
        p.add_argument("--at", type=float, nargs=3, metavar=("X", "Y", "Z"), required=True, help="centre [m]")
        p.add_argument("--yaw", type=float, default=0.0, help="rotation about z [rad]")
        p.add_argument("--frame", default="world", help="frame of --at (any frame TF connects to the planner's)")
        if name == "add":
            p.add_argument("--box", type=float, nargs=3, metavar=("X", "Y", "Z"), help="box sizes [m]")
            p.add_argument("--sphere", type=float, nargs=1, metavar="R", help="sphere radius [m]")
            p.add_argument("--cylinder", type=float, nargs=2, metavar=("H", "R"), help="height, radius about z [m]")
    p = sub.add_parser("remove", help="remove an object (--all: every one)")
    p.add_argument("id", nargs="?", default="")
    p.add_argument("--all", action="store_true")
    p = sub.add_parser("list", help="list the runtime objects")
    p.add_argument("--json", action="store_true")
    ap.add_argument("--timeout", type=float, default=30.0, help="seconds to wait for the service and its answer")
    args = ap.parse_args(argv)

    from vistamp_msgs.srv import ApplyCollisionObjects, GetCollisionObjects

    from vistamp_ros.planning.status import Status

    if args.command == "list":
        resp = call_once("vistamp-objects", GetCollisionObjects, GET, GetCollisionObjects.Request(), args.timeout,
                         args.timeout)
        if isinstance(resp, int):
            return resp
        rows = [{"id": o.id, "frame": o.header.frame_id,
                 "position": [o.pose.position.x, o.pose.position.y, o.pose.position.z],
                 "shapes": [{"type": int(p.type), "dimensions": [float(d) for d in p.dimensions]}
                            for p in o.primitives] + [{"mesh_triangles": len(m.triangles)} for m in o.meshes]}
                for o in resp.objects]
        if args.json:
            print(json.dumps(rows))
        else:
            for r in rows:
                print(f"{r['id']}: at {np.round(r['position'], 4).tolist()} in {r['frame']}, shapes {r['shapes']}")
            print(f"{len(rows)} runtime object(s)")
        return 0
    try:
        change = build_change(args)
    except ValueError as exc:
        print(f"vistamp-objects: {exc}", file=sys.stderr)
        return 2
    resp = call_once("vistamp-objects", ApplyCollisionObjects, APPLY, ApplyCollisionObjects.Request(objects=[change]),
                     args.timeout, args.timeout)
    if isinstance(resp, int):
        return resp
    try:
        name = Status(resp.result_code).name
    except ValueError:
        name = f"UNKNOWN({resp.result_code})"
    print(f"result: {name} ({resp.result_code})")
    print(f"message: {resp.message}")
    print(f"objects: {', '.join(resp.object_ids) or 'none'}")
    return 0 if resp.result_code == Status.SUCCESS else 1


if __name__ == "__main__":
    sys.exit(main())
