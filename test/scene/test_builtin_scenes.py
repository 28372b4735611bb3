"""The shipped scenes load and have the geometry the paper (and reference-implementation.md) describes."""

import numpy as np
import pytest

from vistamp_ros.scene.loader import builtin_scenes, load_scene
from vistamp_ros.scene.query import box, boxes_overlapping, points_in_boxes

EPS = 1e-9
REACH = 0.3 * 2**0.5 + 0.85  # mobile base half-diagonal (0.6 x 0.6 m box) + UR5 reach: ample for folded poses


@pytest.fixture(scope="module")
def room():
    return load_scene("double_room")


@pytest.fixture(scope="module")
def cell():
    return load_scene("ur5_cell")


def horizontal_clearance(scene, xy):
    """Smallest horizontal distance from the vertical line through ``xy`` to any box."""
    d = np.maximum(np.maximum(scene.boxes[:, 0, :2] - xy, xy - scene.boxes[:, 1, :2]), 0.0)
    return float(np.min(np.linalg.norm(d, axis=1)))


def grid(lo, hi, n=25):
    """(n^3, 3) points of a regular grid strictly inside [lo, hi] (flat axes stay flat)."""
    axes = [np.array([a]) if a == b else np.linspace(a, b, n + 2)[1:-1] for a, b in zip(lo, hi)]
    return np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)


@pytest.mark.parametrize("name", ["double_room", "ur5_cell", "tiny"])
def test_builtin_loads(name):
    assert name in builtin_scenes()
    s = load_scene(name)
    assert s.name == name and s.default_robot in ("ur5_mobile", "ur5_fixed")
    assert s.start_states and s.target_regions
    # every obstacle inside the workspace
    assert np.all(s.boxes[:, 0] >= s.workspace_lo - EPS) and np.all(s.boxes[:, 1] <= s.workspace_hi + EPS)
    for m in s.meshes:
        assert np.all(m.bounds[0] >= s.workspace_lo) and np.all(m.bounds[1] <= s.workspace_hi)
    for c in s.spheres:
        assert np.all(c[:3] - c[3] >= s.workspace_lo) and np.all(c[:3] + c[3] <= s.workspace_hi)
    # target regions are free space: no box cuts into one (touching from below = standing on it is fine)
    for r in s.target_regions.values():
        assert boxes_overlapping(s, r.lo, r.hi) == [], r.name
        for c in s.spheres:
            assert np.linalg.norm(np.clip(c[:3], r.lo, r.hi) - c[:3]) > c[3], r.name
        for m in s.meshes:
            assert np.any(m.bounds[0] > r.hi) or np.any(m.bounds[1] < r.lo), r.name


# ---------------------------------------------------------------------------------------------- double room
# reference-implementation.md, verbatim
SHELF_Z = [(0.53, 0.73), (1.03, 1.23), (1.53, 1.73)]
SHELF_XY = {"mid": ((0.11, 0.31), (-2.125, 2.125)), "e": ((1.94, 2.14), (-2.125, 2.125)),
            "n": ((0.15, 2.15), (1.94, 2.14)), "s": ((0.15, 2.15), (-2.14, -1.94))}
BIN_Y = [(-2.14, -1.56), (-1.425, -0.575), (-0.425, 0.425), (0.575, 1.425), (1.56, 2.14)]
BIN_X = {"e": (-0.51, -0.11), "w": (-2.14, -1.74)}
DOOR = ((-1.625, -0.625), (0.0, 2.1))  # x span, z span; in the south wall y in [-2.25, -2.15]
WINDOW_Z = (0.75, 1.65)
WINDOWS = {  # wall -> (axis of the span, fixed coordinate of the wall's mid-plane, spans)
    "e": (1, 2.2, [(-1.7, -1.1), (-0.3, 0.3), (1.1, 1.7)]),
    "n": (0, 2.2, [(0.2, 0.7), (0.875, 1.375), (1.55, 2.05)]),
    "s": (0, -2.2, [(0.2, 0.7), (0.875, 1.375), (1.55, 2.05)]),
}


def test_double_room_counts(room):
    np.testing.assert_array_equal(room.workspace_lo, [-5, -5, 0])
    np.testing.assert_array_equal(room.workspace_hi, [5, 5, 2.5])
    assert len(room.boxes) == 90  # 24 room walls + 4 perimeter + 12 boards + 10 x 5 container plates
    groups = [r.group for r in room.target_regions.values()]
    assert groups.count("window") == 12 and groups.count("door") == 10


@pytest.mark.parametrize("wall", sorted(SHELF_XY))
@pytest.mark.parametrize("tier", [1, 2, 3])
def test_shelf_slab_sits_on_board_against_wall(room, wall, tier):
    (x0, x1), (y0, y1) = SHELF_XY[wall]
    z0, z1 = SHELF_Z[tier - 1]
    r = room.target_regions[f"shelf_{wall}_{tier}"]
    np.testing.assert_allclose([r.lo, r.hi], [[x0, y0, z0], [x1, y1, z1]], atol=1e-12)
    assert r.group == "window"
    b = box(room, f"board_{wall}_{tier}")
    assert b[1, 2] == pytest.approx(z0) and b[1, 2] - b[0, 2] == pytest.approx(0.02)  # the plate under the slab
    assert np.all(b[0, :2] <= r.lo[:2] + EPS) and np.all(b[1, :2] >= r.hi[:2] - EPS)  # covers its footprint
    depth = min(b[1, :2] - b[0, :2])
    assert depth == pytest.approx(0.21)
    walls = [n for n in boxes_overlapping(room, b[0], b[1], strict=False) if n.startswith("wall")]
    assert walls, "board touches no wall"
    assert not [n for n in boxes_overlapping(room, b[0], b[1]) if not n.startswith("board")]  # never inside one
    # and the slab keeps <= 1 cm from that wall's face
    gaps = [max(np.max(box(room, w)[0] - r.hi), np.max(r.lo - box(room, w)[1])) for w in walls]
    assert min(gaps) <= 0.01 + EPS


@pytest.mark.parametrize("side", ["e", "w"])
@pytest.mark.parametrize("k", [1, 2, 3, 4, 5])
def test_container_encloses_its_cavity(room, side, k):
    name = f"bin_{side}{k}"
    (x0, x1), (y0, y1) = BIN_X[side], BIN_Y[k - 1]
    plates = np.array([box(room, f"{name}.{f}") for f in ("-z", "-x", "+x", "-y", "+y")])
    assert f"{name}.+z" not in room.box_names
    np.testing.assert_allclose([plates[:, 0].min(0), plates[:, 1].max(0)], [[x0, y0, 0], [x1, y1, 1]], atol=1e-12)
    cav = room.target_regions[name]
    assert cav.group == "door"
    np.testing.assert_allclose([cav.lo, cav.hi], [[x0 + .02, y0 + .02, .02], [x1 - .02, y1 - .02, 1]], atol=1e-12)
    assert not points_in_boxes(room, grid(cav.lo, cav.hi, 8)).any()
    # the cavity is closed on its 5 sides: mid-plates around it are solid, the top is open
    lo, hi = cav.lo, cav.hi
    for axis, value in [(0, lo[0] - .01), (0, hi[0] + .01), (1, lo[1] - .01), (1, hi[1] + .01), (2, .01)]:
        a, b = lo.copy(), hi.copy()
        a[axis] = b[axis] = value
        assert points_in_boxes(room, grid(a, b, 10)).all(), (axis, value)
    assert not points_in_boxes(room, grid([lo[0], lo[1], 1.005], [hi[0], hi[1], 1.005], 10)).any()


def room_wall_points(n=60):
    """Mid-thickness points of the rooms' outer walls and the partition: (points, wall tag)."""
    s = np.linspace(-2.24, 2.24, n)
    z = np.linspace(0.01, 2.49, n // 2)
    pts, tags = [], []
    for tag, fixed_axis, value in [("w", 0, -2.2), ("e", 0, 2.2), ("s", 1, -2.2), ("n", 1, 2.2), ("mid", 0, 0.0)]:
        u, zz = np.meshgrid(s, z, indexing="ij")
        p = np.zeros((u.size, 3))
        p[:, fixed_axis], p[:, 1 - fixed_axis], p[:, 2] = value, u.ravel(), zz.ravel()
        pts.append(p)
        tags += [tag] * len(p)
    return np.concatenate(pts), np.array(tags)


def in_opening(p, tag):
    """Is this wall point inside the door or a window (by the spec, not the YAML)?"""
    x, y, z = p
    if tag == "s" and DOOR[0][0] < x < DOOR[0][1] and z < DOOR[1][1]:
        return True
    if tag in WINDOWS and WINDOW_Z[0] < z < WINDOW_Z[1]:
        axis, _, spans = WINDOWS[tag]
        return any(a < p[axis] < b for a, b in spans)
    return False


def test_rooms_closed_except_door_and_windows(room):
    pts, tags = room_wall_points()
    solid = points_in_boxes(room, pts)
    expected_open = np.array([in_opening(p, t) for p, t in zip(pts, tags)])
    assert expected_open.sum() > 100  # the grid does hit the openings
    np.testing.assert_array_equal(solid, ~expected_open)
    # so the door room has no window: its west and north walls and the partition are solid
    assert solid[(tags == "w") | (tags == "mid") | ((tags == "n") & (pts[:, 0] < 0))].all()


def test_door_is_free_and_centred_on_passage(room):
    (x0, x1), (z0, z1) = DOOR
    assert (x0 + x1) / 2 == pytest.approx((-1.74 + -0.51) / 2) and x1 - x0 == pytest.approx(1.0)
    doorway = grid([x0, -2.25, z0], [x1, -2.15, z1], 12)
    assert not points_in_boxes(room, doorway).any()
    # jambs and lintel are where the door ends
    assert points_in_boxes(room, [[x0 - 0.01, -2.2, 1.0], [x1 + 0.01, -2.2, 1.0], [-1.1, -2.2, z1 + 0.01]]).all()
    # the way in is clear: from the corridor through the door up the passage between the container rows
    path = grid([x0 + 0.1, -3.5, 0.0], [x1 - 0.1, 1.5, 2.0], 12)
    assert not points_in_boxes(room, path).any()


@pytest.mark.parametrize("wall", sorted(WINDOWS))
def test_windows_see_through(room, wall):
    axis, mid, spans = WINDOWS[wall]
    normal = 1 - axis
    for a, b in spans:
        assert b - a in (pytest.approx(0.5), pytest.approx(0.6))
        # a horizontal line through the window centre at z = 1.2 from 0.5 m outside to 0.3 m inside is free
        t = np.linspace(-0.3, 0.5, 81) * np.sign(mid)
        p = np.zeros((len(t), 3))
        p[:, axis], p[:, normal], p[:, 2] = (a + b) / 2, mid + t, 1.2
        assert not points_in_boxes(room, p).any()


def test_corridor_is_empty_and_start_clear(room):
    for lo, hi in [([2.25, -4.95, 0], [4.95, 4.95, 2.5]), ([-4.95, -4.95, 0], [-2.25, 4.95, 2.5]),
                   ([-4.95, 2.25, 0], [4.95, 4.95, 2.5]), ([-4.95, -4.95, 0], [4.95, -2.25, 2.5])]:
        assert boxes_overlapping(room, lo, hi) == []
    st = room.start_states["corridor"]
    assert st.robot == "ur5_mobile" and st.q.shape == (9,)
    np.testing.assert_allclose(st.q[:3], [3.6, 0.0, np.pi])
    # any robot within REACH of the base axis and below 2.4 m is clear
    x, y = st.q[:2]
    assert boxes_overlapping(room, [x - REACH, y - REACH, 0.0], [x + REACH, y + REACH, 2.4]) == []
    assert horizontal_clearance(room, st.q[:2]) == pytest.approx(1.35)


def test_perimeter_walls_close_the_workspace(room):
    for side in "ewns":
        b = box(room, f"perimeter_{side}")
        assert np.min(b[1] - b[0]) == pytest.approx(0.05)
        assert np.any(np.isclose(b[0], room.workspace_lo)[:2] & np.isclose(b[1, :2] - b[0, :2], 0.05)) or \
            np.any(np.isclose(b[1], room.workspace_hi)[:2] & np.isclose(b[1, :2] - b[0, :2], 0.05))
    ring = [[4.975, 0, 1], [-4.975, 0, 1], [0, 4.975, 1], [0, -4.975, 1], [4.975, 4.975, 1], [-4.975, -4.975, 1]]
    assert points_in_boxes(room, ring).all()


# ------------------------------------------------------------------------------------------------ ur5 cell
def test_cell_table_and_nested_shelf(cell):
    assert cell.default_robot == "ur5_fixed"
    top = box(cell, "table_top")
    assert top[1, 2] == pytest.approx(0.75)
    legs = np.array([box(cell, f"table_leg_{i}") for i in range(1, 5)])
    assert np.all(legs[:, 0, 2] == 0) and np.allclose(legs[:, 1, 2], top[0, 2])  # floor to plate
    assert np.all((legs[:, 0, :2] >= top[0, :2]) & (legs[:, 1, :2] <= top[1, :2]))
    extent = {}
    for name in ("outer", "middle", "inner"):
        plates = np.array([box(cell, f"shelf_{name}.{f}") for f in ("+x", "-y", "+y", "+z")])
        assert f"shelf_{name}.-x" not in cell.box_names  # open front towards the robot
        extent[name] = np.array([plates[:, 0].min(0), plates[:, 1].max(0)])
        assert extent[name][0, 2] == pytest.approx(0.75)  # stands on the table
    assert [extent[n][1, 2] for n in ("inner", "middle", "outer")] == pytest.approx([1.05, 1.35, 1.65])
    for small, big in (("inner", "middle"), ("middle", "outer")):
        assert np.all(extent[small][0] >= extent[big][0] - EPS) and np.all(extent[small][1] <= extent[big][1] + EPS)


@pytest.mark.parametrize("name, z, below", [("table", 0.75, "table_top"), ("shelf_1", 0.75, "table_top"),
                                            ("shelf_2", 1.05, "shelf_inner.+z"), ("shelf_3", 1.35, "shelf_middle.+z")])
def test_cell_regions_stand_on_surfaces(cell, name, z, below):
    r = cell.target_regions[name]
    assert r.group == name and r.lo[2] == pytest.approx(z)
    b = box(cell, below)
    assert b[1, 2] == pytest.approx(z)
    assert np.all(b[0, :2] <= r.lo[:2]) and np.all(b[1, :2] >= r.hi[:2])


def test_cell_home_clear_of_table(cell):
    st = cell.start_states["home"]
    assert st.robot == "ur5_fixed" and st.q.shape == (6,)
    # UR home: upper arm vertical, forearm level, wrist hanging; relative to the mount (-0.3, 0, 0.75) the links
    # stay within x in [-0.08, 0.53], |y| <= 0.21, z in [-0.02, 0.58]: that box holds nothing but the mount plane
    assert boxes_overlapping(cell, [-0.38, -0.21, 0.73], [0.23, 0.21, 1.33]) == []
    platform = box(cell, "platform")  # the arm's stand stops 8 cm below the mount (the base_link sphere cover)
    assert platform[1, 2] == pytest.approx(0.67) and platform[0, 2] == 0.0
    from vistamp_ros.collision.exact import ExactChecker
    from vistamp_ros.collision.fast import FastChecker
    from vistamp_ros.robot import load_robot

    robot = load_robot("ur5_fixed")
    assert FastChecker(robot, cell).state_valid(st.q) and ExactChecker(robot, cell).state_valid(st.q)


# -------------------------------------------------------------------------------------------------- tiny
def test_tiny_has_every_kind():
    s = load_scene("tiny")
    np.testing.assert_allclose(s.workspace_hi - s.workspace_lo, [4, 4, 2.5])
    assert len(s.spheres) == 1 and len(s.meshes) == 1 and len(s.meshes[0].faces) == 4
    assert {"crate", "wall.0", "bin.-z"} <= set(s.box_names) and "bin.+z" not in s.box_names
    assert not points_in_boxes(s, grid([1.0, -0.3, 0.8], [1.1, 0.3, 1.4], 6)).any()  # window
    assert points_in_boxes(s, [[1.05, 0, 0.5], [1.05, 0, 1.6], [1.05, 0.8, 1.1]]).all()  # wall around it
    x, y = s.start_states["center"].q[:2]
    assert horizontal_clearance(s, np.array([x, y])) > REACH
    centres = np.r_[s.spheres[:, :3], s.meshes[0].vertices]
    assert np.all(np.linalg.norm(centres[:, :2] - [x, y], axis=1) - np.r_[s.spheres[:, 3], np.zeros(4)] > REACH)


# ------------------------------------------------------------------------------------- start states vs robot
@pytest.mark.parametrize("name", ["double_room", "ur5_cell", "tiny"])
def test_start_states_clear_by_link_bounding_boxes(name):
    """Each link's mesh AABB at the start state misses every obstacle's AABB and stays in the workspace."""
    pytest.importorskip("vistamp_ros.robot.kinematics", reason="robot/ not available")
    from vistamp_ros.robot.model import load_robot
    from vistamp_ros.viz.render import robot_triangles

    s = load_scene(name)
    obstacles = list(s.boxes) + [np.stack([c[:3] - c[3], c[:3] + c[3]]) for c in s.spheres]
    obstacles += [m.bounds for m in s.meshes]
    for st in s.start_states.values():
        robot = load_robot(st.robot)
        assert len(st.q) == robot.dof
        assert np.all(st.q >= robot.lower) and np.all(st.q <= robot.upper)
        for tris in robot_triangles(robot, st.q):
            lo, hi = tris.reshape(-1, 3).min(0), tris.reshape(-1, 3).max(0)
            assert np.all(lo >= s.workspace_lo - 0.005) and np.all(hi <= s.workspace_hi)  # base_link: 3 mm below
            for olo, ohi in obstacles:
                assert not np.all((lo < ohi) & (hi > olo)), (st.name, olo, ohi)
