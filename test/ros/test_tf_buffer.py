"""Frames without tf2_ros: the frame graph (pure), vistamp-static-tf's file reading, and /tf_static over DDS from a
vistamp-static-tf process into a TfListener."""

from __future__ import annotations

import sys

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from ros import helpers as H
from vistamp_ros.paths import config_dir
from vistamp_ros.ros.static_tf import StaticTfError, read_config, transform_matrix
from vistamp_ros.ros.tf_buffer import FrameGraph, FrameLookupError


def _pose(rng):
    m = np.eye(4)
    m[:3, :3] = Rotation.random(random_state=int(rng.integers(1 << 30))).as_matrix()
    m[:3, 3] = rng.normal(size=3)
    return m


def test_chains_and_inverses_through_the_graph():
    rng = np.random.default_rng(0)
    a, b = _pose(rng), _pose(rng)
    g = FrameGraph()
    g.set_transform("world", "base", a)
    g.set_transform("/base", "camera", b)  # a leading "/" is ignored
    np.testing.assert_allclose(g.lookup("world", "camera"), a @ b, atol=1e-12)
    np.testing.assert_allclose(g.lookup("camera", "world"), np.linalg.inv(a @ b), atol=1e-12)
    np.testing.assert_array_equal(g.lookup("camera", "camera"), np.eye(4))
    with pytest.raises(FrameLookupError, match="'elsewhere'.*'world'.*known frames: base, camera, world"):
        g.lookup("world", "elsewhere")
    with pytest.raises(ValueError, match="rigid"):
        g.set_transform("world", "bad", np.full((4, 4), np.nan))


def test_dynamic_transforms_are_taken_near_the_stamp():
    g = FrameGraph(tolerance=0.2)
    for t in (10.0, 11.0, 12.0):
        m = np.eye(4)
        m[0, 3] = t
        g.set_transform("world", "tool", m, stamp=t)
    assert g.lookup("world", "tool", 11.1)[0, 3] == 11.0
    assert g.lookup("world", "tool", 0.0)[0, 3] == 12.0  # 0: the latest
    with pytest.raises(FrameLookupError):
        g.lookup("world", "tool", 11.5)  # no sample within 0.2 s
    g.set_transform("world", "tool", np.eye(4))  # a static transform of the pair wins at every stamp
    assert g.lookup("world", "tool", 11.5)[0, 3] == 0.0


def test_static_tf_file_and_entries(tmp_path):
    good = tmp_path / "cam.yaml"
    good.write_text("transforms:\n  - {parent: world, child: cam, xyz: [1, 2, 3], rpy: [0, 0, 1.5707963267948966]}\n"
                    "  - {parent: cam, child: optical, quaternion: [-0.5, 0.5, -0.5, 0.5]}\n")
    (p0, c0, m0), (p1, c1, m1) = read_config(good)
    assert (p0, c0, p1, c1) == ("world", "cam", "cam", "optical")
    np.testing.assert_allclose(m0[:3, 3], [1, 2, 3])
    np.testing.assert_allclose(m0[:3, :3] @ [1, 0, 0], [0, 1, 0], atol=1e-12)  # yaw 90 deg: x -> y
    np.testing.assert_allclose(m1[:3, :3] @ [0, 0, 1], [1, 0, 0], atol=1e-12)  # optical z = camera x
    for entry, match in (({"child": "c"}, "missing"), ({"parent": "a", "child": "a"}, "two non-empty"),
                         ({"parent": "a", "child": "b", "rpy": [0, 0], "xyz": [0, 0, 0]}, "reshape"),
                         ({"parent": "a", "child": "b", "quaternion": [0, 0, 0, 0]}, "non-zero"),
                         ({"parent": "a", "child": "b", "rpy": [0, 0, 0], "quaternion": [0, 0, 0, 1]}, "not both")):
        with pytest.raises(StaticTfError, match=match):
            transform_matrix(entry, "entry")
    empty = tmp_path / "empty.yaml"
    empty.write_text("transforms: []\n")
    with pytest.raises(StaticTfError, match="non-empty list"):
        read_config(empty)
    assert len(read_config(config_dir() / "cell_camera.yaml")) == 1  # the shipped example reads


@pytest.mark.ros
def test_static_tf_process_reaches_a_listener_over_dds(ros, tmp_path):
    from vistamp_ros.ros.background import BackgroundNode
    from vistamp_ros.ros.processes import LoggedProcess
    from vistamp_ros.ros.tf_buffer import TfListener

    class Listener(BackgroundNode):
        def setup(self):
            self.tf = TfListener(self.node)

    proc = LoggedProcess([sys.executable, "-m", "vistamp_ros.ros.static_tf", "--parent", "world", "--child",
                          "zed_left_camera_frame", "--xyz", "-0.6", "0", "1.9", "--rpy", "0", "0.7", "0"],
                         ros.env, tmp_path / "static_tf.log")
    listener = Listener(ros.domain_id, "test_tf_listener")
    try:
        m = listener.tf.lookup("world", "zed_left_camera_frame", timeout=H.DISCOVERY + 10.0)
        np.testing.assert_allclose(m[:3, 3], [-0.6, 0.0, 1.9], atol=1e-9)
        np.testing.assert_allclose(m[:3, :3], Rotation.from_euler("xyz", [0, 0.7, 0]).as_matrix(), atol=1e-9)
        with pytest.raises(FrameLookupError, match="'nowhere'"):
            listener.tf.lookup("world", "nowhere", timeout=0.1)
    finally:
        listener.close()
        proc.proc.terminate()
        proc.proc.wait(timeout=20)
        assert proc.proc.returncode == 0, proc.output()
