"""``vistamp-render``: draw a scene (optionally a robot state, its flashlight cone and targets) to a PNG.

Examples::

    vistamp-render --scene double_room --out out/double_room.png
    vistamp-render --scene double_room --robot ur5_mobile --state corridor --out out/corridor.png
    vistamp-render --scene tiny --q -0.3 0 0 0 -1.57 1.57 -1.57 -1.57 0 --target 1.6 0 1.1 0.1 --out out/t.png
"""

from __future__ import annotations

import argparse
import sys

import numpy as np


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="vistamp-render", description=__doc__.split("\n\n")[0])
    p.add_argument("--scene", required=True, help="built-in scene name or path to a scene yaml")
    p.add_argument("--out", required=True, help="PNG file to write")
    p.add_argument("--robot", help="robot name or yaml (default: the scene's default_robot when a state is drawn)")
    p.add_argument("--state", action="append", default=[], help="start state of the scene to draw (repeatable)")
    p.add_argument("--q", action="append", nargs="+", type=float, default=[], metavar="Q",
                   help="a configuration to draw (repeatable)")
    p.add_argument("--target", action="append", nargs=4, type=float, default=[], metavar=("X", "Y", "Z", "R"),
                   help="a target sphere (repeatable)")
    p.add_argument("--no-cone", action="store_true", help="do not draw the flashlight cone of drawn states")
    p.add_argument("--view", nargs=2, type=float, default=(30.0, -60.0), metavar=("ELEV", "AZIM"))
    p.add_argument("--bounds", nargs=6, type=float, metavar=("XLO", "YLO", "ZLO", "XHI", "YHI", "ZHI"),
                   help="crop of the 3D panel (default: the scene's content)")
    return p


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    from vistamp_ros.scene.loader import SceneError, load_scene
    from vistamp_ros.viz.render import render_scene

    try:
        scene = load_scene(args.scene)
        states = []
        for name in args.state:
            if name not in scene.start_states:
                raise SceneError(f"scene {scene.name!r} has no start state {name!r} "
                                 f"(have: {', '.join(scene.start_states) or 'none'})")
            states.append(scene.start_states[name])
    except SceneError as exc:
        print(f"vistamp-render: {exc}", file=sys.stderr)
        return 2
    qs = [s.q for s in states] + [np.array(q) for q in args.q]
    robot, cones = None, []
    if qs:
        robot_name = args.robot or (states[0].robot if states else scene.default_robot)
        if not robot_name:
            print("vistamp-render: give --robot (the scene has no default_robot)", file=sys.stderr)
            return 2
        try:
            from vistamp_ros.robot.model import load_robot
            from vistamp_ros.robot.kinematics import flashlight_ray

            robot = load_robot(robot_name)
            for q in qs:
                if len(q) != robot.dof:
                    raise ValueError(f"configuration has {len(q)} values, robot {robot.name!r} has {robot.dof} joints")
            if not args.no_cone:
                for q in qs:
                    apex, axis = flashlight_ray(robot, q)
                    cones.append((apex, axis, robot.fov.half_angle, robot.fov.range))
        except (ImportError, ValueError) as exc:
            print(f"vistamp-render: cannot draw the robot: {exc}", file=sys.stderr)
            return 2
    bounds = None if args.bounds is None else np.reshape(args.bounds, (2, 3))
    out = render_scene(scene, args.out, robot=robot, states=qs, cones=cones, targets=args.target,
                       view=tuple(args.view), bounds=bounds)
    print(out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
