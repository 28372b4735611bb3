"""FK against pinocchio built independently from the same URDF (planar base composed in pinocchio)."""

import numpy as np
import pinocchio as pin
import pytest

from vistamp_ros.robot import kinematics as K
from vistamp_ros.robot.ik import RZ_PI


def pin_model(robot):
    """The arm from the URDF; for the mobile robot a PX+PY+RZ composite joint with the arm appended at the mount."""
    arm = pin.buildModelFromUrdf(str(robot.urdf_path))
    M = pin.XYZQUATToSE3(np.r_[robot.spec.mount_xyz, pin.Quaternion(pin.rpy.rpyToMatrix(*robot.spec.mount_rpy)).coeffs()])
    if robot.n_base == 0:
        return arm, M, None
    jc = pin.JointModelComposite()
    jc.addJoint(pin.JointModelPX())
    jc.addJoint(pin.JointModelPY())
    jc.addJoint(pin.JointModelRZ())
    base = pin.Model()
    jid = base.addJoint(0, jc, pin.SE3.Identity(), "planar_base")
    body = base.addJointFrame(jid)
    base.appendBodyToJoint(jid, pin.Inertia.Random(), pin.SE3.Identity())
    fid = base.addFrame(pin.Frame("mount", jid, body, M, pin.FrameType.OP_FRAME))
    full = pin.appendModel(base, arm, fid, pin.SE3.Identity())
    return full, pin.SE3.Identity(), jid


def pin_configuration(model, q):
    """Our joint values as pinocchio's configuration: a continuous joint (RevoluteUnbounded) is (cos q, sin q)."""
    out, k = [], 0
    for joint in model.joints[1:]:
        if joint.nq == 2 and joint.nv == 1:
            out += [np.cos(q[k]), np.sin(q[k])]
        else:
            out += list(q[k:k + joint.nv])
        k += joint.nv
    return np.array(out)


@pytest.mark.parametrize("name", ["ur5_mobile", "ur5_fixed", "ur10e_mobile", "ur3e_fixed"])
def test_fk_matches_pinocchio(name, rng):
    """Our URDF reader + FK kernels against pinocchio's own URDF parser and FK on the shipped robots (the UR5 of
    example-robot-data; ur_description's UR10e and UR3e, whose wrist 3 is continuous, with tilted tools)."""
    from vistamp_ros.robot import load_robot

    robot = load_robot(name)
    model, world_M, base_jid = pin_model(robot)
    assert model.nv == robot.dof
    data = model.createData()
    Q = robot.sample(rng, 1200)
    P = K.link_poses_batch(robot, Q)
    tool = K.frame_poses_batch(robot, Q, [robot.tool0_frame])[:, 0]
    apex, axis = K.flashlight_rays(robot, Q)
    worst_t, worst_R = 0.0, 0.0
    for n, q in enumerate(Q):
        pin.framesForwardKinematics(model, data, pin_configuration(model, q))
        for li, ln in enumerate(robot.link_names):
            if ln == "base_box":
                ref = data.oMi[base_jid]
            else:
                ref = world_M * data.oMf[model.getFrameId("tool0" if ln == "flashlight" else ln)]
            worst_t = max(worst_t, np.abs(P[n, li, :3, 3] - ref.translation).max())
            worst_R = max(worst_R, np.abs(P[n, li, :3, :3] - ref.rotation).max())
        T0 = (world_M * data.oMf[model.getFrameId("tool0")]).homogeneous
        assert np.abs(tool[n] - T0).max() < 1e-9
        beam = T0 @ robot.flashlight_mount  # the flashlight's base; its beam along +z, the apex at its length
        assert np.allclose(apex[n], beam[:3, 3] + robot.flashlight_length * beam[:3, 2], atol=1e-9)
        assert np.allclose(axis[n], beam[:3, 2], atol=1e-12)
    assert worst_t <= 1e-9, worst_t
    assert worst_R <= 1e-9, worst_R
    assert np.allclose(P[:, :, 3], [0, 0, 0, 1])


def test_single_and_batch_agree(robot, rng):
    Q = robot.sample(rng, 50)
    P = K.link_poses_batch(robot, Q)
    for n in range(0, 50, 7):
        assert np.array_equal(K.link_poses(robot, Q[n]), P[n])
        assert np.array_equal(K.tool0_pose(robot, Q[n]), K.frame_poses_batch(robot, Q[n : n + 1], [robot.tool0_frame])[0, 0])
        a, x = K.flashlight_ray(robot, Q[n])
        assert np.isclose(np.linalg.norm(x), 1.0)


def test_arm_chain_matches_ur_analytic_fk(fixed, rng):
    """A third, independent FK: the UR DH chain of ur-analytic-ik (base frame = base_link turned pi about z)."""
    ur5 = pytest.importorskip("ur_analytic_ik", reason="ur-analytic-ik has no wheel for this Python").ur5
    for q in fixed.sample(rng, 200):
        T = np.linalg.inv(fixed.mount) @ K.tool0_pose(fixed, q)
        assert np.abs(RZ_PI @ T - ur5.forward_kinematics(*q)).max() < 1e-9


def test_mobile_base_moves_everything(mobile):
    q = np.zeros(mobile.dof)
    q2 = q.copy()
    q2[:3] = [1.0, -2.0, np.pi / 2]
    P, P2 = K.link_poses(mobile, q), K.link_poses(mobile, q2)
    Tb = np.eye(4)
    Tb[:3, :3] = [[0, -1, 0], [1, 0, 0], [0, 0, 1]]
    Tb[:3, 3] = [1.0, -2.0, 0.0]
    assert np.allclose(P2, Tb @ P, atol=1e-12)
    assert np.allclose(P[0], np.eye(4))  # base box frame on the floor at the origin
    assert np.allclose(P[1][:3, 3], [0, 0, 0.4])  # arm on the box top centre


def test_bad_shapes(robot):
    with pytest.raises(ValueError, match="expected states of shape"):
        K.link_poses_batch(robot, np.zeros((3, robot.dof + 1)))


def test_fk_matches_pinocchio_with_tilted_mount(tmp_path, rng):
    """A non-trivial mount (xyz + rpy) exercises our rpy convention against pinocchio's."""
    import yaml

    from vistamp_ros.paths import config_dir
    from vistamp_ros.robot import load_robot

    doc = yaml.safe_load((config_dir() / "robots" / "ur5_fixed.yaml").read_text())
    doc["base"]["mount"] = {"xyz": [0.3, -0.2, 0.75], "rpy": [0.4, -0.3, 2.0]}
    path = tmp_path / "tilted.yaml"
    path.write_text(yaml.safe_dump(doc))
    robot = load_robot(path)
    model, world_M, _ = pin_model(robot)
    data = model.createData()
    fid = model.getFrameId("tool0")
    for q in robot.sample(rng, 200):
        pin.framesForwardKinematics(model, data, pin_configuration(model, q))
        assert np.abs(K.tool0_pose(robot, q) - (world_M * data.oMf[fid]).homogeneous).max() < 1e-9
