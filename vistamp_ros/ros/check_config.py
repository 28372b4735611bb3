"""vistamp-check-config: load a cell's configuration the way the planner will, print what it describes, and name
every problem found.

    vistamp-check-config --robot ur5_fixed --scene ur5_cell --camera config/cell_camera.yaml --png out/cell.png
    vistamp-check-config --robot my_cell/robot.yaml --urdf /tmp/robot_description.urdf --scene my_cell/scene.yaml

Checks, in order: the robot file and its URDF (meshes, joints, links, limits, the tool's link and mount, the IK's
fit to the arm: `robot/model.py` raises with the file, entry and problem); the scene file; every start state of
the scene for this robot (joint count, limits, collisions with the exact checker); the camera extrinsic file
(`vistamp-static-tf`'s format). Printed: the arm's DH lengths and whether IK is refined on the URDF, joint limits,
the beam (apex pose in tool0, aperture, range) and where the apex can reach, the scene's extent. ``--png`` draws
the scene with the robot at its start states and their beams.

Exit codes: 0 nothing wrong, 1 problems found (each printed on a line starting with "problem:"), 2 a file that
cannot be loaded at all (the message names it).
"""

from __future__ import annotations

import argparse
import sys

import numpy as np


def parse_args(argv):
    p = argparse.ArgumentParser(prog="vistamp-check-config", description=__doc__.split("\n\n")[0])
    p.add_argument("--robot", required=True, help="robot name or yaml path")
    p.add_argument("--urdf", help="a URDF to use instead of the robot file's arm.urdf (e.g. a saved /robot_description)")
    p.add_argument("--scene", help="scene name or yaml path")
    p.add_argument("--camera", help="camera extrinsic yaml (vistamp-static-tf --config format)")
    p.add_argument("--png", help="draw the scene with the robot at its start states to this PNG")
    return p.parse_args(argv)


def describe_robot(robot) -> list[str]:
    from vistamp_ros.planning.feasibility import apex_reach

    apex = robot.flashlight_offset
    lines = [f"robot {robot.name}: {robot.dof} joints ({', '.join(robot.joint_names)}), URDF {robot.urdf_path}",
             f"  {robot.ik_summary}"]
    for name, lo, hi, v in zip(robot.joint_names, robot.lower, robot.upper, robot.velocity_limits):
        lines.append(f"  {name}: [{lo:.4f}, {hi:.4f}], {v:.3f}/s")
    z = apex[:3, 2]
    tilt = np.degrees(np.arccos(np.clip(z @ np.array([0.0, 0.0, 1.0]), -1.0, 1.0)))
    lines.append(f"  tool: flashlight on {robot.spec.flashlight_link} (mount xyz {robot.spec.flashlight_xyz.tolist()}, "
                 f"rpy {robot.spec.flashlight_rpy.tolist()}); beam apex in {robot.spec.tip_link} at "
                 f"{np.round(apex[:3, 3], 4).tolist()} m, axis {np.round(z, 4).tolist()} ({tilt:.1f} deg from its z); "
                 f"aperture {np.degrees(2 * robot.fov.half_angle):.1f} deg, range {robot.fov.range:g} m")
    reach = apex_reach(robot)
    if reach is not None:
        lines.append(f"  the beam apex stays within {reach.length:.3f} m of the first arm joint's origin (at "
                     f"{reach.z:.3f} m height)")
    lines.append(f"  collision: {len(robot.spheres_radius)} spheres on {len(robot.link_names)} links; "
                 f"{len(robot.self_collision_pairs)} self-collision pairs checked")
    return lines


def check_start_states(robot, scene) -> tuple[list[str], list[str]]:
    from vistamp_ros.collision.exact import ExactChecker

    lines, problems = [], []
    exact = ExactChecker(robot, scene)
    for name, state in scene.start_states.items():
        q = np.asarray(state.q, dtype=np.float64)
        if len(q) != robot.dof:
            if state.robot in ("", robot.name):
                problems.append(f"start state {name!r} has {len(q)} joints, robot {robot.name} has {robot.dof}")
            continue
        if not robot.within_limits(q, 1e-9):
            problems.append(f"start state {name!r} is outside {robot.name}'s joint limits: {q.tolist()}")
        elif not exact.state_valid(q):
            problems.append(f"start state {name!r} is in collision (exact meshes) for {robot.name}")
        else:
            lines.append(f"  start state {name!r}: within limits, collision-free")
    return lines, problems


def main(argv=None) -> int:
    args = parse_args(argv)
    from vistamp_ros.robot.model import load_robot
    from vistamp_ros.robot.spec import RobotError

    try:
        robot = load_robot(args.robot, urdf=args.urdf)
    except (RobotError, OSError) as exc:
        print(f"vistamp-check-config: cannot load robot: {exc}", file=sys.stderr)
        return 2
    out, problems = describe_robot(robot), []
    scene = None
    if args.scene:
        from vistamp_ros.scene.loader import SceneError, load_scene

        try:
            scene = load_scene(args.scene)
        except (SceneError, OSError, ValueError) as exc:
            print(f"vistamp-check-config: cannot load scene: {exc}", file=sys.stderr)
            return 2
        lo, hi = scene.workspace_lo, scene.workspace_hi
        out.append(f"scene {scene.name}: workspace {np.round(lo, 3).tolist()} .. {np.round(hi, 3).tolist()}, "
                   f"{len(scene.start_states)} start states")
        lines, found = check_start_states(robot, scene)
        out += lines
        problems += found
    if args.camera:
        from vistamp_ros.ros.static_tf import StaticTfError, read_config

        try:
            for parent, child, m in read_config(args.camera):
                out.append(f"camera: {child} in {parent} at {np.round(m[:3, 3], 4).tolist()} m")
        except StaticTfError as exc:
            problems.append(f"camera extrinsic: {exc}")
    if args.png:
        if scene is None:
            problems.append("--png needs --scene")
        else:
            from vistamp_ros.robot.kinematics import flashlight_ray
            from vistamp_ros.viz.render import render_scene

            qs = [np.asarray(s.q) for s in scene.start_states.values() if len(s.q) == robot.dof]
            cones = [(*flashlight_ray(robot, q), robot.fov.half_angle, robot.fov.range) for q in qs]
            out.append(f"drawn: {render_scene(scene, args.png, robot=robot, states=qs, cones=cones)}")
    print("\n".join(out))
    for text in problems:
        print(f"problem: {text}")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
