"""render_scene / vistamp-render write PNGs that actually show the scene, the cones and the targets."""

import numpy as np
import pytest
from matplotlib.image import imread

from vistamp_ros.geometry.primitives import Cone, FieldOfView, Sphere
from vistamp_ros.scene.loader import load_scene
from vistamp_ros.viz import cli
from vistamp_ros.viz.render import box_kinds, content_bounds, render_scene
from vistamp_ros.viz.shapes import box_edges, box_faces, cone_outline_points, cone_quads, sphere_quads


@pytest.fixture(scope="module")
def tiny():
    return load_scene("tiny")


def pixels(path):
    img = imread(path)
    assert img.shape[:2] == (800, 1600)
    return img[:, :, :3]


def changed(a, b):
    """Fraction of changed pixels in the (left 3D, right plan) halves."""
    diff = np.any(np.abs(a - b) > 0.02, axis=2)
    return diff[:, :800].mean(), diff[:, 800:].mean()


def test_render_writes_nontrivial_png(tmp_path, tiny):
    out = render_scene(tiny, tmp_path / "sub" / "tiny.png")
    assert out == tmp_path / "sub" / "tiny.png" and out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert out.stat().st_size > 30_000
    img = pixels(out)
    non_white = np.any(img < 0.95, axis=2)
    assert non_white[:, :800].mean() > 0.05 and non_white[:, 800:].mean() > 0.05


def test_targets_and_cones_show_in_both_panels(tmp_path, tiny):
    base = pixels(render_scene(tiny, tmp_path / "a.png", bounds=[[-2, -2, 0], [2, 2, 2.5]]))
    with_target = pixels(render_scene(tiny, tmp_path / "b.png", targets=[Sphere([1.6, 0.0, 1.1], 0.15)],
                                      bounds=[[-2, -2, 0], [2, 2, 2.5]]))
    left, right = changed(base, with_target)
    assert left > 1e-4 and right > 1e-4
    # the plan shows the target where it is: right half of the plan panel (x = 1.6 > 0), around the middle row
    diff = np.any(np.abs(base - with_target) > 0.02, axis=2)[:, 800:]
    rows, cols = np.nonzero(diff)
    assert 300 < rows.mean() < 500 and cols.mean() > 400
    cone = Cone([-0.3, 0.0, 1.0], [1.0, 0.0, 0.05], FieldOfView(0.26, 3.0))
    with_cone = pixels(render_scene(tiny, tmp_path / "c.png", cones=[cone], bounds=[[-2, -2, 0], [2, 2, 2.5]]))
    left, right = changed(base, with_cone)
    assert left > 0.005 and right > 0.01


def test_double_room_renders(tmp_path):
    room = load_scene("double_room")
    kinds = box_kinds(room)
    assert [(kinds == k).sum() for k in (0, 1, 2)] == [4, 24, 62]  # perimeter, room walls, boards + bins
    lo, hi = content_bounds(room)
    np.testing.assert_allclose(lo[:2], [-2.65, -2.65]) and np.testing.assert_allclose(hi[:2], [2.65, 2.65])
    out = render_scene(room, tmp_path / "room.png", targets=[(-0.3, 0.0, 0.5, 0.15)])
    assert out.stat().st_size > 50_000


def test_states_need_a_robot(tmp_path, tiny):
    with pytest.raises(ValueError, match="without a robot"):
        render_scene(tiny, tmp_path / "x.png", states=[np.zeros(9)])


def test_shapes():
    assert box_faces([0, 0, 0], [1, 2, 3]).shape == (6, 4, 3) and box_edges([0, 0, 0], [1, 2, 3]).shape == (12, 2, 3)
    lengths = np.linalg.norm(np.diff(box_edges([0, 0, 0], [1, 2, 3]), axis=1)[:, 0], axis=1)
    assert sorted(lengths) == [1] * 4 + [2] * 4 + [3] * 4
    quads = sphere_quads([1, 2, 3], 0.5)
    np.testing.assert_allclose(np.linalg.norm(quads.reshape(-1, 3) - [1, 2, 3], axis=1), 0.5)
    apex, axis, th, h = np.array([1.0, 0, 1]), np.array([0, 1.0, 1]) / 2**0.5, 0.3, 2.0
    for pts in (cone_quads(apex, axis, th, h).reshape(-1, 3), cone_outline_points(apex, axis, th, h)[1:]):
        v = pts - apex
        r = np.linalg.norm(v, axis=1)
        assert np.all(r <= h + 1e-9)
        ang = np.arccos(np.clip(v[r > 1e-9] @ axis / r[r > 1e-9], -1, 1))
        assert np.all(ang <= th + 1e-9) and ang.max() == pytest.approx(th)


def test_cli_renders_and_reports_errors(tmp_path, capsys):
    out = tmp_path / "cli.png"
    assert cli.main(["--scene", "tiny", "--out", str(out), "--target", "1.6", "0", "1.1", "0.1"]) == 0
    assert out.stat().st_size > 30_000 and str(out) in capsys.readouterr().out
    assert cli.main(["--scene", "nope", "--out", str(out)]) == 2
    assert "no built-in scene 'nope'" in capsys.readouterr().err
    assert cli.main(["--scene", "tiny", "--state", "nowhere", "--out", str(out)]) == 2
    assert "no start state 'nowhere'" in capsys.readouterr().err


def test_render_robot_state(tmp_path, tiny):
    kin = pytest.importorskip("vistamp_ros.robot.kinematics", reason="robot/ not written yet")
    from vistamp_ros.robot.model import load_robot

    robot = load_robot("ur5_mobile")
    q = tiny.start_states["center"].q
    bounds = [[-2, -2, 0], [2, 2, 2.5]]
    base = pixels(render_scene(tiny, tmp_path / "a.png", bounds=bounds))
    apex, axis = kin.flashlight_ray(robot, q)
    drawn = pixels(render_scene(tiny, tmp_path / "b.png", robot=robot, states=[q],
                                cones=[(apex, axis, robot.fov.half_angle, robot.fov.range)], bounds=bounds))
    left, right = changed(base, drawn)
    assert left > 0.01 and right > 0.01
    assert cli.main(["--scene", "tiny", "--state", "center", "--out", str(tmp_path / "c.png")]) == 0


def test_cli_q_and_bad_q(tmp_path, capsys):
    pytest.importorskip("vistamp_ros.robot.kinematics", reason="robot/ not written yet")
    q = ["-0.3", "0", "0", "0", "-1.57", "1.57", "0", "1.57", "0"]
    out = tmp_path / "q.png"
    assert cli.main(["--scene", "tiny", "--robot", "ur5_mobile", "--q", *q, "--out", str(out)]) == 0
    assert out.stat().st_size > 30_000
    assert cli.main(["--scene", "tiny", "--q", *q[:6], "--out", str(out)]) == 2
    assert "has 6 values" in capsys.readouterr().err
