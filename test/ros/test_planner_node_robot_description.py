"""The planner takes the arm from /robot_description (std_msgs/String, transient local, as robot_state_publisher
publishes it): a calibrated UR10e description published by this test's peer is the model the node plans on and
verifies with; waiting for one that never comes is a clear start-up error."""

from __future__ import annotations

import numpy as np
import pytest

from ros import helpers as H

TARGET = H.SIDE_TARGET


@pytest.mark.ros
def test_a_calibrated_description_on_the_topic_is_the_model_planned_and_verified_on(tmp_path):
    from std_msgs.msg import String

    from robot.ur_descriptions import VENDORED, perturbed_urdf
    from vistamp_ros.collision.exact import ExactChecker
    from vistamp_ros.geometry.primitives import Sphere
    from vistamp_ros.planning.verify import reference_visible_fraction
    from vistamp_ros.robot.kinematics import flashlight_ray
    from vistamp_ros.robot.model import load_robot
    from vistamp_ros.ros import conversions as conv
    from vistamp_ros.ros.robot_description import description_qos, description_sha
    from vistamp_ros.scene.loader import load_scene

    calibrated = perturbed_urdf((VENDORED / "urdf" / "ur10e.urdf").read_text(), np.random.default_rng(7),
                                xyz_m=0.004, rpy_rad=0.004)
    urdf = tmp_path / "calibrated.urdf"
    urdf.write_text(calibrated)
    model = load_robot("ur10e_mobile", urdf=urdf)  # (its sphere covers are then on disk for the node too)
    assert not model.ur_dh.exact
    scene = load_scene("double_room")
    ros = H.ModuleRos()
    publisher_peer = H.Peer(ros.domain_id, "robot_state_publisher_stand_in")
    try:
        pub = publisher_peer.node.create_publisher(String, "/robot_description", description_qos())
        pub.publish(String(data=calibrated))  # once, before the planner starts: transient local delivers it
        params = {"scene": "double_room", "robot": "ur10e_mobile", "robot_description_topic": "/robot_description",
                  "cache_dir": str(tmp_path / "cache"), "autosave_period": 0.0}
        proc, peer = H.start_and_connect(ros, tmp_path / "planner.log", params, "test_robot_description")
        try:
            resp = peer.call(H.make_request(center=TARGET, start=H.START, planner="fov_rrt", seed=1, time_limit=30.0))
            _, positions, _ = H.check_trajectory(resp, model, scene, H.START, TARGET, 0.1)  # its FK: to 1e-9
            exact = ExactChecker(model, scene)  # its meshes: every waypoint and segment collision-free
            assert exact.first_invalid_segment(positions) == -1
            goal = conv.joint_state_to_config(resp.goal_state, tuple(model.joint_names))
            nominal = load_robot("ur10e_mobile")
            apex, axis = flashlight_ray(nominal, goal)
            moved = np.linalg.norm(apex - flashlight_ray(model, goal)[0])
            assert moved > 1e-3  # the calibration moves the beam: a plan made on the nominal arm would differ
            other = reference_visible_fraction(apex, axis, nominal.fov, Sphere(TARGET, 0.1), scene)
            assert other != pytest.approx(resp.visible_fraction, abs=1e-9)
        finally:
            peer.close()
            rc = proc.terminate()
        out = proc.output()
        assert rc == 0, out
        assert f"robot description from /robot_description: {len(calibrated)} bytes, sha256 " \
               f"{description_sha(calibrated)[:16]}" in out, out
        assert "IK solutions refined on the URDF" in out
    finally:
        publisher_peer.close()
        ros.close()


@pytest.mark.ros
def test_no_description_on_the_topic_is_a_start_up_error(tmp_path):
    ros = H.ModuleRos()
    try:
        params = {"scene": "double_room", "robot": "ur10e_mobile", "robot_description_topic": "/nobody_publishes_this",
                  "robot_description_timeout": 2.0, "cache_dir": str(tmp_path / "cache")}
        proc = H.PlannerProcess(ros.env, tmp_path / "planner.log", params)
        assert proc.proc.wait(timeout=120) == 2
        out = proc.output()
        assert "no robot description on '/nobody_publishes_this' within 2 s" in out, out
    finally:
        ros.close()
