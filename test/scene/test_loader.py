"""load_scene: valid files load into the right arrays; every kind of bad file is rejected with a clear message."""

import copy
import math
import shutil

import numpy as np
import pytest
import yaml

from vistamp_ros.paths import config_dir
from vistamp_ros.scene.loader import SceneError, load_scene, rpy_matrix

BASE = {
    "name": "t",
    "workspace": {"lo": [-2, -2, 0], "hi": [2, 2, 2]},
    "default_robot": "ur5_mobile",
    "boxes": [
        {"name": "a", "lo": [0, 0, 0], "hi": [1, 1, 1]},
        {"name": "b", "center": [-1, -1, 0.5], "size": [0.2, 0.4, 1.0]},
    ],
    "walls": [{"name": "w", "lo": [1.5, -1, 0], "hi": [1.6, 1, 2],
               "holes": [{"name": "door", "span": [-0.4, 0.4], "z": [0, 1.5]}]}],
    "open_boxes": [{"name": "bin", "lo": [-1.5, 0.5, 0], "hi": [-1, 1, 0.5], "thickness": 0.02}],
    "spheres": [{"name": "s", "center": [0, -1, 1], "radius": 0.25}],
    "target_regions": [{"name": "r", "lo": [0, 0, 1], "hi": [1, 1, 1.2], "group": "g"}],
    "start_states": [{"name": "st", "q": [0, 0, 0, 0, -1.57, 1.57, -1.57, -1.57, 0]}],
}


def write(tmp_path, data, name="scene.yaml"):
    path = tmp_path / name
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def test_valid_file_loads(tmp_path):
    s = load_scene(write(tmp_path, BASE))
    assert s.name == "t" and s.default_robot == "ur5_mobile"
    assert s.box_names == ("a", "b", "w.0", "w.1", "w.2", "bin.-z", "bin.-x", "bin.+x", "bin.-y", "bin.+y")
    assert s.boxes.shape == (10, 2, 3)
    np.testing.assert_allclose(s.boxes[1], [[-1.1, -1.2, 0], [-0.9, -0.8, 1]])
    np.testing.assert_allclose(s.spheres, [[0, -1, 1, 0.25]])
    assert s.target_regions["r"].group == "g"
    assert s.start_states["st"].robot == "ur5_mobile" and s.start_states["st"].q.shape == (9,)
    assert s.source == str(tmp_path / "scene.yaml")


def test_bare_name_resolves_to_config_dir():
    assert load_scene("tiny").source == str(config_dir() / "scenes" / "tiny.yaml")


def test_unknown_builtin_lists_available():
    with pytest.raises(SceneError, match=r"no built-in scene 'nope'.*double_room"):
        load_scene("nope")


def test_missing_path(tmp_path):
    with pytest.raises(SceneError, match="not found"):
        load_scene(tmp_path / "absent.yaml")


def test_mesh_is_placed(tmp_path):
    shutil.copy(config_dir() / "scenes" / "meshes" / "tetra.stl", tmp_path / "m.stl")
    data = copy.deepcopy(BASE)
    data["meshes"] = [{"name": "m", "file": "m.stl", "position": [1, 0, 0], "rpy": [0, 0, math.pi / 2], "scale": 2}]
    s = load_scene(write(tmp_path, data))
    raw = np.array([[0, 0, 0], [0.4, 0, 0], [0, 0.4, 0], [0.1, 0.1, 0.5]])  # tetra.stl, float32 on disk
    expected = 2 * raw @ rpy_matrix([0, 0, math.pi / 2]).T + [1, 0, 0]
    got = s.meshes[0].vertices
    assert got.shape == (4, 3)
    assert all(np.min(np.linalg.norm(got - e, axis=1)) < 1e-6 for e in expected)
    assert np.min(np.linalg.norm(got - [0.8, 0.2, 1.0], axis=1)) < 1e-6  # apex: (0.2, 0.2, 1) turned 90 deg
    assert s.all_triangles().shape == (4, 3, 3)


def test_rpy_matrix_is_urdf_convention():
    r, p, y = 0.3, -0.4, 1.1
    rx = np.array([[1, 0, 0], [0, math.cos(r), -math.sin(r)], [0, math.sin(r), math.cos(r)]])
    ry = np.array([[math.cos(p), 0, math.sin(p)], [0, 1, 0], [-math.sin(p), 0, math.cos(p)]])
    rz = np.array([[math.cos(y), -math.sin(y), 0], [math.sin(y), math.cos(y), 0], [0, 0, 1]])
    np.testing.assert_allclose(rpy_matrix([r, p, y]), rz @ ry @ rx, atol=1e-15)


def _set(path, value):
    def edit(d):
        *head, last = path
        for k in head:
            d = d[k]
        if value is _DELETE:
            del d[last]
        elif isinstance(d, list) and last == len(d):
            d.append(value)
        else:
            d[last] = value
    return edit


_DELETE = object()

BAD = {
    "missing top key": (_set(["workspace"], _DELETE), ["missing key 'workspace'"]),
    "unknown top key": (_set(["obstacles"], []), ["unknown key 'obstacles'"]),
    "missing box key": (_set(["boxes", 1, "name"], _DELETE), ["boxes[1]", "missing key 'name'"]),
    "unknown box key": (_set(["boxes", 0, "colour"], "red"), ["boxes[0] 'a'", "unknown key 'colour'"]),
    "box both forms": (_set(["boxes", 0, "size"], [1, 1, 1]), ["boxes[0] 'a'", "either lo/hi or center/size"]),
    "box no corners": (_set(["boxes", 0], {"name": "a"}), ["boxes[0] 'a'", "missing key 'lo'"]),
    "wrong length": (_set(["boxes", 0, "lo"], [0, 0]), ["boxes[0] 'a'", "lo must have 3 numbers, got 2"]),
    "not a number": (_set(["boxes", 0, "hi", 1], "x"), ["boxes[0] 'a'", "hi[1] must be a number"]),
    "bool is no number": (_set(["boxes", 0, "hi", 1], True), ["boxes[0] 'a'", "hi[1] must be a number"]),
    "nan": (_set(["boxes", 0, "hi", 2], float("nan")), ["boxes[0] 'a'", "hi[2] must be finite"]),
    "inf": (_set(["spheres", 0, "center", 0], float("inf")), ["spheres[0] 's'", "center[0] must be finite"]),
    "lo > hi": (_set(["boxes", 0, "hi", 2], -1), ["boxes[0] 'a'", "lo >= hi on z"]),
    "flat box": (_set(["boxes", 0, "hi", 0], 0), ["boxes[0] 'a'", "lo >= hi on x"]),
    "negative size": (_set(["boxes", 1, "size", 0], -0.2), ["boxes[1] 'b'", "size must be non-negative"]),
    "negative radius": (_set(["spheres", 0, "radius"], -0.1), ["spheres[0] 's'", "radius must be positive"]),
    "zero radius": (_set(["spheres", 0, "radius"], 0), ["spheres[0] 's'", "radius must be positive"]),
    "empty workspace": (_set(["workspace", "hi", 2], 0), ["workspace", "empty"]),
    "region outside": (_set(["target_regions", 0, "hi", 2], 2.5), ["target_regions[0] 'r'", "outside the workspace"]),
    "region lo > hi": (_set(["target_regions", 0, "lo", 0], 2), ["target_regions[0] 'r'", "lo > hi on x"]),
    "duplicate box": (_set(["boxes", 1, "name"], "a"), ["boxes[1] 'a'", "duplicate name 'a'", "boxes[0] 'a'"]),
    "sphere reuses box name": (_set(["spheres", 0, "name"], "b"), ["spheres[0] 'b'", "duplicate name 'b'"]),
    "expanded name clash": (_set(["boxes", 1, "name"], "w.1"), ["walls[0] 'w'", "duplicate name 'w.1'"]),
    "duplicate region": (_set(["target_regions", 1], {"name": "r", "lo": [0, 0, 0], "hi": [0, 0, 0]}),
                         ["target_regions[1] 'r'", "duplicate name 'r'"]),
    "hole outside wall": (_set(["walls", 0, "holes", 0, "z"], [0, 2.5]), ["walls[0] 'w'", "not inside the wall"]),
    "hole wrong length": (_set(["walls", 0, "holes", 0, "span"], [0.1]),
                          ["walls[0] 'w' holes[0] 'door'", "span must have 2 numbers"]),
    "holes overlap": (_set(["walls", 0, "holes", 1], {"span": [0.3, 0.6], "z": [1, 1.8]}),
                      ["walls[0] 'w'", "holes[1] overlaps holes[0]"]),
    "bad open face": (_set(["open_boxes", 0, "open"], ["top"]), ["open_boxes[0] 'bin'", "unknown face 'top'"]),
    "too thick": (_set(["open_boxes", 0, "thickness"], 0.3), ["open_boxes[0] 'bin'", "too small"]),
    "q not list": (_set(["start_states", 0, "q"], 3), ["start_states[0] 'st'", "q must be a list"]),
    "no robot for start": (_set(["default_robot"], _DELETE), ["start_states[0] 'st'", "robot"]),
    "missing mesh file": (_set(["meshes"], [{"name": "m", "file": "nothere.stl"}]),
                          ["meshes[0] 'm'", "mesh file not found", "nothere.stl"]),
    "section not list": (_set(["boxes"], {"name": "a"}), ["boxes", "expected a list"]),
    "entry not mapping": (_set(["boxes", 0], [0, 1]), ["boxes[0]", "expected a mapping"]),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_file_rejected(tmp_path, case):
    edit, fragments = BAD[case]
    data = copy.deepcopy(BASE)
    edit(data)
    path = write(tmp_path, data, "bad.yaml")
    with pytest.raises(SceneError) as err:
        load_scene(path)
    msg = str(err.value)
    assert str(path) in msg
    for frag in fragments:
        assert frag in msg, f"{frag!r} not in {msg!r}"


def test_not_yaml(tmp_path):
    path = tmp_path / "broken.yaml"
    path.write_text("name: [unclosed\n")
    with pytest.raises(SceneError, match="broken.yaml: not valid YAML"):
        load_scene(path)


def test_broken_mesh_file(tmp_path):
    (tmp_path / "junk.stl").write_bytes(b"")
    data = copy.deepcopy(BASE)
    data["meshes"] = [{"name": "m", "file": "junk.stl"}]
    with pytest.raises(SceneError, match=r"meshes\[0\] 'm'.*junk.stl"):
        load_scene(write(tmp_path, data))


def test_content_hash_tracks_geometry_not_names(tmp_path):
    h0 = load_scene(write(tmp_path, BASE, "a.yaml")).content_hash()
    renamed = copy.deepcopy(BASE)
    renamed["name"] = "other"
    renamed["boxes"][0]["name"] = "renamed"
    renamed["target_regions"][0]["name"] = "r2"
    renamed["start_states"][0]["name"] = "st2"
    assert load_scene(write(tmp_path, renamed, "b.yaml")).content_hash() == h0
    for edit in (_set(["boxes", 0, "hi", 2], 1.01), _set(["spheres", 0, "radius"], 0.3),
                 _set(["workspace", "hi", 0], 3), _set(["walls", 0, "holes", 0, "z"], [0, 1.6]),
                 _set(["open_boxes", 0, "thickness"], 0.03)):
        moved = copy.deepcopy(BASE)
        edit(moved)
        assert load_scene(write(tmp_path, moved, "c.yaml")).content_hash() != h0
    # meshes count too
    shutil.copy(config_dir() / "scenes" / "meshes" / "tetra.stl", tmp_path / "m.stl")
    with_mesh = copy.deepcopy(BASE)
    with_mesh["meshes"] = [{"name": "m", "file": "m.stl"}]
    h_mesh = load_scene(write(tmp_path, with_mesh, "d.yaml")).content_hash()
    with_mesh["meshes"][0]["position"] = [0, 0, 0.1]
    assert h_mesh != h0 and load_scene(write(tmp_path, with_mesh, "d.yaml")).content_hash() != h_mesh
