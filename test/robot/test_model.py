import numpy as np
import pytest
import yaml

from vistamp_ros.paths import config_dir
from vistamp_ros.robot import OutOfBounds, RobotError, load_robot

UR = ("shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint", "wrist_1_joint", "wrist_2_joint", "wrist_3_joint")


def test_mobile_contract(mobile):
    assert mobile.name == "ur5_mobile" and mobile.dof == 9 and mobile.n_base == 3
    assert mobile.joint_names == ("base_x", "base_y", "base_yaw") + UR
    assert mobile.arm_joint_names == UR
    assert np.allclose(mobile.lower[:3], [-5, -5, -np.pi]) and np.allclose(mobile.upper[:3], [5, 5, np.pi])
    assert np.allclose(mobile.lower[3:], [-2 * np.pi, -2 * np.pi, -np.pi, -2 * np.pi, -2 * np.pi, -2 * np.pi])
    assert np.allclose(mobile.velocity_limits, [1, 1, 1] + [np.pi] * 6)
    assert np.allclose(mobile.acceleration_limits, [1, 1, 1] + [3.14] * 6)
    assert np.isclose(mobile.fov.half_angle, np.deg2rad(15)) and mobile.fov.range == 3.0
    assert np.allclose(mobile.flashlight_offset[:3, 3], [0, 0, 0.12]) and np.allclose(mobile.flashlight_offset[:3, :3], np.eye(3))
    assert np.allclose(mobile.joint_weights, np.array([9, 9, 9, 8, 7, 6, 5, 4, 3]) / 9)
    assert mobile.link_names[0] == "base_box" and mobile.link_names[-1] == "flashlight" and len(mobile.link_names) == 9


def test_fixed_contract(fixed):
    assert fixed.dof == 6 and fixed.n_base == 0 and fixed.joint_names == UR
    assert np.isclose(fixed.fov.half_angle, np.deg2rad(5))
    assert "base_box" not in fixed.link_names and len(fixed.link_names) == 8


def test_arrays_are_read_only(mobile):
    with pytest.raises(ValueError):
        mobile.lower[0] = 0.0


def test_clamp(mobile):
    q = np.zeros(9)
    q[2] = np.pi + 5e-4  # a hair outside: clamped
    q[5] = -np.pi - 1e-4
    out = mobile.clamp(q)
    assert out[2] == np.pi and out[5] == -np.pi and np.array_equal(out[[0, 1, 3, 4, 6, 7, 8]], q[[0, 1, 3, 4, 6, 7, 8]])
    assert q[2] == np.pi + 5e-4  # input not modified
    q[5] = -np.pi - 0.01
    with pytest.raises(OutOfBounds, match="elbow_joint") as exc:
        mobile.clamp(q)
    assert exc.value.joint == "elbow_joint"
    Q = np.zeros((3, 9))
    Q[1, 0] = 5.0009
    assert mobile.clamp(Q)[1, 0] == 5.0
    Q[2, 0] = np.nan
    with pytest.raises(OutOfBounds, match="base_x"):
        mobile.clamp(Q)
    with pytest.raises(ValueError, match="shape"):
        mobile.clamp(np.zeros(6))
    assert mobile.clamp(np.full(9, 0.1), tol=0.0)[0] == 0.1


def test_distance(mobile, rng):
    q0, q1 = mobile.sample(rng), mobile.sample(rng)
    w = mobile.joint_weights
    assert np.isclose(mobile.distance(q0, q1), np.sqrt(np.sum((w * (q1 - q0)) ** 2)))
    assert mobile.distance(q0, q0) == 0.0
    Q = mobile.sample(rng, 5)
    d = mobile.distance(q0, Q)
    assert d.shape == (5,) and np.allclose(d, [mobile.distance(q0, q) for q in Q])
    step = np.zeros(9)
    step[0] = 0.01
    assert np.isclose(mobile.distance(np.zeros(9), step), 0.01)  # 1 cm of base = 0.01


def test_unknown_name():
    with pytest.raises(RobotError, match="unknown robot 'ur7'.*ur5_fixed"):
        load_robot("ur7")


def _write(tmp_path, mutate, base="ur5_mobile"):
    doc = yaml.safe_load((config_dir() / "robots" / f"{base}.yaml").read_text())
    mutate(doc)
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(doc))
    return path


def _set(path, value):
    def f(doc):
        d = doc
        for k in path[:-1]:
            d = d[k]
        if value is KeyError:
            del d[path[-1]]
        else:
            d[path[-1]] = value

    return f


BAD = [
    (("arm", "urdf"), KeyError, r"arm\.urdf: missing required entry"),
    (("arm", "urdf"), "package://no-such-package/robot.urdf", r"arm\.urdf: .*no ROS package, Python distribution or vendored package .* named 'no-such-package'"),
    (("arm", "urdf"), "/nonexistent/robot.urdf", r"arm\.urdf: URDF file not found"),
    (("arm", "tip_link"), "tool9", r"arm\.root_link/arm\.tip_link: .*no link named 'tool9'"),
    (("base", "joints", "base_x", "lower"), 6.0, r"base\.joints\.base_x: lower limit 6\.0 > upper limit 5\.0"),
    (("base", "joints", "base_y", "velocity"), 0.0, r"base\.joints\.base_y\.velocity: must be positive"),
    (("base", "joints", "base_yaw"), KeyError, r"base\.joints\.base_yaw: missing required entry"),
    (("arm", "velocity_limit"), -3.0, r"arm\.velocity_limit: must be positive"),
    (("arm", "acceleration_limit"), "fast", r"arm\.acceleration_limit: expected a finite number"),
    (("arm", "position_limits", "elbow_joint"), [1.0, -1.0], r"arm\.position_limits\.elbow_joint: lower limit 1\.0 > upper limit -1\.0"),
    (("arm", "position_limits", "elbow_joint"), [-4.0, 4.0], r"arm\.position_limits\.elbow_joint: .*widens the URDF limits"),
    (("arm", "position_limits", "elbo_joint"), [-1.0, 1.0], r"arm\.position_limits: unknown arm joints \['elbo_joint'\]"),
    (("base", "type"), "legged", r"base\.type: expected 'planar' or 'fixed'"),
    (("base", "box", "size"), [0.6, 0.6], r"base\.box\.size: expected a list of 3 finite numbers"),
    (("base", "mount", "xyz"), KeyError, r"base\.mount\.xyz: missing required entry"),
    (("flashlight", "fov", "aperture_deg"), 200.0, r"flashlight\.fov\.aperture_deg: must be below 180"),
    (("flashlight", "radius"), KeyError, r"flashlight: give the tool.s geometry as exactly one of radius .* got none"),
    (("joint_weights", "wrist_3_joint"), KeyError, r"joint_weights: missing weights for \['wrist_3_joint'\]"),
    (("collision", "spheres", "forearm_link"), 0, r"collision\.spheres\.forearm_link: expected a positive integer"),
    (("arm", "collision_links"), ["base_link", "tool9_link"], r"collision\.spheres\.tool9_link: missing required entry"),
    (("arm", "stow_pose"), [0.0, 1.0], r"arm\.stow_pose: expected 6 joint angles, got 2"),
    (("arm", "stow_pose"), [0.0, "up", 0.0, 0.0, 0.0, 0.0], r"arm\.stow_pose: expected a list of finite joint angles"),
    (("arm", "stow_pose"), [0.0, 0.0, 4.0, 0.0, 0.0, 0.0], r"arm\.stow_pose: .* is outside the joint limits"),
]


@pytest.mark.parametrize("keys,value,message", BAD, ids=[".".join(b[0]) + f"={b[1]!r}"[:30] for b in BAD])
def test_bad_files_name_file_entry_problem(tmp_path, keys, value, message):
    path = _write(tmp_path, _set(keys, value))
    with pytest.raises(RobotError, match=message) as exc:
        load_robot(path)
    assert str(path) in str(exc.value)


def test_not_yaml_and_not_mapping(tmp_path):
    p = tmp_path / "x.yaml"
    p.write_text("name: [unclosed")
    with pytest.raises(RobotError, match="not valid YAML"):
        load_robot(p)
    p.write_text("- a\n- b\n")
    with pytest.raises(RobotError, match=r"<top level>: expected a mapping"):
        load_robot(p)
    with pytest.raises(RobotError, match="robot file not found"):
        load_robot(tmp_path / "missing.yaml")


def test_collision_link_not_on_chain(tmp_path):
    def mutate(doc):
        doc["arm"]["collision_links"].append("ee_link")
        doc["collision"]["spheres"]["ee_link"] = 1

    with pytest.raises(RobotError, match=r"arm\.collision_links: 'ee_link' is not on the chain"):
        load_robot(_write(tmp_path, mutate))


def test_relative_urdf_path(tmp_path):
    from vistamp_ros.robot.urdf import package_share

    urdf = package_share("example-robot-data") / "robots/ur_description/urdf/ur5_robot.urdf"
    (tmp_path / "sub").mkdir()
    (tmp_path / "sub" / "ur5.urdf").write_text(urdf.read_text())
    # package:// mesh URIs inside a copied URDF still resolve through the installed wheel
    robot = load_robot(_write(tmp_path, _set(("arm", "urdf"), "sub/ur5.urdf"), base="ur5_fixed"))
    assert robot.dof == 6 and robot.urdf_path == tmp_path / "sub" / "ur5.urdf"


def test_the_ur5_limits_come_from_ur_descriptions_joint_limits_file(tmp_path):
    """Velocities and positions from config/robots/ur_description/config/ur5/joint_limits.yaml (`!degrees`, has_* flags);
    its missing acceleration limits leave arm.acceleration_limit; a limit in the file narrows the URDF."""
    from vistamp_ros.paths import config_dir
    from vistamp_ros.robot.joint_limits import read_joint_limits
    from vistamp_ros.robot.model import load_robot
    from vistamp_ros.robot.spec import RobotError

    limits = read_joint_limits(config_dir() / "robots" / "ur_description" / "config" / "ur5" / "joint_limits.yaml")
    assert limits["elbow_joint"].upper == pytest.approx(np.pi) and limits["wrist_3_joint"].velocity == np.pi
    assert all(v.acceleration is None for v in limits.values())
    robot = load_robot("ur5_fixed")
    np.testing.assert_allclose(robot.velocity_limits, np.pi)  # the URDF says 3.15 and 3.2
    np.testing.assert_allclose(robot.acceleration_limits, 3.14)
    # a narrower file limit wins; a bad entry is named
    text = (config_dir() / "robots" / "ur_description" / "config" / "ur5" / "joint_limits.yaml").read_text()
    narrow = tmp_path / "limits.yaml"
    narrow.write_text(text.replace("max_velocity: !degrees  180.0", "max_velocity: !degrees  90.0", 1)
                      .replace("has_acceleration_limits: false", "has_acceleration_limits: true\n    "
                               "max_acceleration: 2.0", 1))
    robot_file = tmp_path / "ur5_narrow.yaml"
    robot_file.write_text((config_dir() / "robots" / "ur5_fixed.yaml").read_text()
                          .replace("joint_limits: ur_description/config/ur5/joint_limits.yaml", f"joint_limits: {narrow}"))
    narrowed = load_robot(str(robot_file))
    assert narrowed.velocity_limits[0] == pytest.approx(np.pi / 2) and narrowed.velocity_limits[1] == np.pi
    assert narrowed.acceleration_limits[0] == 2.0 and narrowed.acceleration_limits[1] == 3.14
    narrow.write_text(text.replace("max_velocity: !degrees  180.0", "max_velocity: fast", 1))
    with pytest.raises(RobotError, match="shoulder_pan_joint.max_velocity"):
        load_robot(str(robot_file))


def test_a_shoulder_wound_away_from_the_stow_pose_keeps_to_its_own_sheet():
    """shoulder_lift at -2 pi + 0.05: its copy nearest the stow pose is itself (the stow pose's copy in that winding
    is outside the limits), so the window keeps the shoulder within pi of it; a start in the stow sheet has none."""
    import numpy as np

    from vistamp_ros.robot.model import load_robot

    robot = load_robot("ur5_mobile")
    lift = robot.joint_names.index("shoulder_lift_joint")
    q = np.zeros(robot.dof)
    q[robot.n_base:] = robot.stow_arm
    assert robot.sheet_window(q) is None
    q[lift] = -2 * np.pi + 0.05
    assert robot.winding_offset(q)[lift] == 0.0
    lo, hi = robot.sheet_window(q)
    assert lo[lift] == robot.lower[lift] and hi[lift] == pytest.approx(q[lift] + np.pi)
    others = np.arange(robot.dof) != lift
    assert np.array_equal(lo[others], robot.lower[others]) and np.array_equal(hi[others], robot.upper[others])


def test_a_ur10_description_loads_and_gets_ik_solutions(tmp_path):
    """example-robot-data's UR10 URDF once loaded and gave 0 IK solutions (the IK was the UR5's); the IK's lengths
    are now fitted to the loaded arm, so its tool0 poses are solved."""
    from vistamp_ros.paths import config_dir
    from vistamp_ros.robot.ik import arm_ik
    from vistamp_ros.robot.kinematics import tool0_pose
    from vistamp_ros.robot.model import load_robot

    text = (config_dir() / "robots" / "ur5_fixed.yaml").read_text()
    assert "ur5_robot.urdf" in text and "joint_limits: ur_description/config/ur5/joint_limits.yaml" in text
    ur10 = tmp_path / "ur10_fixed.yaml"
    ur10.write_text(text.replace("ur5_robot.urdf", "ur10_robot.urdf")
                    .replace("joint_limits: ur_description/config/ur5/joint_limits.yaml", "velocity_limit: 2.0")
                    .replace("name: ur5_fixed", "name: ur10_fixed"))
    robot = load_robot(ur10)
    assert robot.ur_dh.a[1] == pytest.approx(-0.612, abs=1e-9) and robot.ur_dh.exact
    q = np.array([0.3, -1.2, 1.0, -0.5, 1.1, 0.4])
    T = np.linalg.inv(robot.mount) @ tool0_pose(robot, q)
    sols = arm_ik(robot, T, variants="one")
    assert len(sols) >= 4 and np.min(np.abs(sols - q).max(axis=1)) < 1e-9


@pytest.mark.parametrize("geometry, extent", [
    ("box: [0.06, 0.04, 0.1]", ([-0.03, -0.02, 0.0], [0.03, 0.02, 0.1])),
    ("mesh: {file: TETRA, scale: [0.1, 0.1, 0.1]}", None),
])
def test_the_tool_can_be_a_box_or_a_mesh(tmp_path, geometry, extent):
    """flashlight.box / flashlight.mesh instead of the cylinder: the flashlight link's mesh and sphere cover are that
    geometry, placed by flashlight.mount in tool0; the beam apex stays at `length` along the tool's z."""
    import trimesh

    from vistamp_ros.paths import config_dir
    from vistamp_ros.robot.model import load_robot
    from vistamp_ros.robot.spec import FLASHLIGHT

    text = (config_dir() / "robots" / "ur3e_fixed.yaml").read_text()
    assert "  radius: 0.025\n" in text
    path = tmp_path / "tool.yaml"
    geometry = geometry.replace("TETRA", str(config_dir() / "scenes" / "meshes" / "tetra.stl"))
    path.write_text(text.replace("  radius: 0.025\n", f"  {geometry}\n").replace("name: ur3e_fixed", "name: tool_test")
                    .replace("ur_description/", f"{config_dir() / 'robots' / 'ur_description'}/"))
    robot = load_robot(path)
    v, _ = robot.link_meshes[robot.link_names.index(FLASHLIGHT)]
    local = (v - robot.flashlight_mount[:3, 3]) @ robot.flashlight_mount[:3, :3]  # in the tool's base frame
    if extent is not None:
        np.testing.assert_allclose(local.min(axis=0), extent[0], atol=1e-12)
        np.testing.assert_allclose(local.max(axis=0), extent[1], atol=1e-12)
    else:
        tetra = trimesh.load(config_dir() / "scenes" / "meshes" / "tetra.stl", force="mesh")
        np.testing.assert_allclose(local.max(axis=0), 0.1 * tetra.vertices.max(axis=0), atol=1e-12)
    assert robot.flashlight_radius is None
    np.testing.assert_allclose(robot.flashlight_offset, robot.flashlight_mount @ np.array(
        [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, robot.flashlight_length], [0, 0, 0, 1.0]]), atol=1e-15)
    spheres = robot.spheres_link == robot.link_names.index(FLASHLIGHT)
    c, rad = robot.spheres_local[spheres], robot.spheres_radius[spheres]
    assert np.all(np.min(np.linalg.norm(v[:, None] - c[None], axis=2) - rad[None], axis=1) <= 1e-9)  # covered


def test_two_tool_geometries_are_refused(tmp_path):
    from vistamp_ros.paths import config_dir
    from vistamp_ros.robot.model import load_robot
    from vistamp_ros.robot.spec import RobotError

    text = (config_dir() / "robots" / "ur3e_fixed.yaml").read_text()
    path = tmp_path / "two.yaml"
    path.write_text(text.replace("  radius: 0.025\n", "  radius: 0.025\n  box: [0.1, 0.1, 0.1]\n"))
    with pytest.raises(RobotError, match=r"flashlight: give the tool's geometry as exactly one of .* got \['radius', 'box'\]"):
        load_robot(path)
