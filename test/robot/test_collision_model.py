import numpy as np
import pytest
import trimesh

from vistamp_ros.robot import kinematics as K
from vistamp_ros.robot.sphere_cover import cover_mesh


def _surface_points(v, f, rng, n=20000):
    """Random area-weighted surface points, every vertex, points along every edge, and near-edge face points."""
    mesh = trimesh.Trimesh(v, f, process=False)
    pts, _ = trimesh.sample.sample_surface(mesh, n, seed=int(rng.integers(1 << 31)))
    tri = v[f]  # (F,3,3)
    t = np.linspace(0.0, 1.0, 7)[1:-1, None, None]
    edges = [tri[:, a] + t * (tri[:, b] - tri[:, a]) for a, b in ((0, 1), (1, 2), (2, 0))]
    w = rng.dirichlet([0.3, 0.3, 0.3], size=(len(f), 4))  # barycentric weights biased to edges and corners
    faces = np.einsum("fkc,fcd->fkd", w, tri).reshape(-1, 3)
    return np.concatenate([pts, v, *[e.reshape(-1, 3) for e in edges], faces])


def _inside_union(points, centres, radii):
    inside = np.zeros(len(points), dtype=bool)
    for c, r in zip(centres, radii):
        inside |= np.einsum("ij,ij->i", points - c, points - c) <= r * r
    return inside


@pytest.mark.parametrize("name", ["ur5_mobile", "ur5_fixed"])
def test_sphere_cover_contains_every_surface_point(name, rng):
    from vistamp_ros.robot import load_robot

    robot = load_robot(name)
    for li, (v, f) in enumerate(robot.link_meshes):
        sel = robot.spheres_link == li
        assert sel.sum() >= 1
        pts = _surface_points(v, f, rng)
        assert len(pts) >= 20000 + len(v)
        inside = _inside_union(pts, robot.spheres_local[sel], robot.spheres_radius[sel])
        assert inside.all(), f"{robot.link_names[li]}: {np.count_nonzero(~inside)} surface points outside its spheres"


def test_base_box_cover_contains_corners_and_solid(mobile, rng):
    li = mobile.link_names.index("base_box")
    centre, half = mobile.link_boxes[li]
    assert np.allclose(centre, [0, 0, 0.2]) and np.allclose(half, [0.3, 0.3, 0.2])
    corners = centre + half * np.array(np.meshgrid([-1, 1], [-1, 1], [-1, 1])).reshape(3, -1).T
    solid = centre + half * rng.uniform(-1, 1, (20000, 3))
    sel = mobile.spheres_link == li
    assert _inside_union(np.concatenate([corners, solid]), mobile.spheres_local[sel], mobile.spheres_radius[sel]).all()


def test_cover_is_exact_on_face_interiors_not_just_vertices():
    """Two long triangles: a vertex-cluster cover would miss their middles; the clipped-polygon cover cannot."""
    v = np.array([[0.0, 0, 0], [1.0, 0, 0], [0.0, 0.05, 0], [1.0, 0.05, 0.02]])
    f = np.array([[0, 1, 2], [1, 3, 2]])
    c, r = cover_mesh(v, f, 4, margin=0.0)
    assert len(r) == 4
    s = np.linspace(0, 1, 2001)[:, None]
    pts = np.concatenate([v[0] + s * (v[1] - v[0]), v[2] + s * (v[3] - v[2]), v[1] + s * (v[2] - v[1])])
    assert _inside_union(pts, c, r + 1e-12).all()


def test_sphere_counts(mobile, fixed):
    arm = [n for n in mobile.link_names if n not in ("base_box",)]
    n_arm = sum(int((mobile.spheres_link == mobile.link_names.index(n)).sum()) for n in arm)
    assert 30 <= n_arm <= 50
    assert len(fixed.spheres_radius) == n_arm
    assert len(mobile.spheres_radius) == n_arm + 18  # 3 x 3 x 2 grid on the base box
    assert np.all(mobile.spheres_radius > 0)


def test_sphere_centers_batch_follow_links(robot, rng):
    Q = robot.sample(rng, 20)
    C = K.sphere_centers_batch(robot, Q)
    P = K.link_poses_batch(robot, Q)
    ref = np.einsum("nsij,sj->nsi", P[:, robot.spheres_link][:, :, :3, :3], robot.spheres_local) + P[:, robot.spheres_link][:, :, :3, 3]
    assert C.shape == (20, len(robot.spheres_radius), 3) and np.allclose(C, ref, atol=1e-12)


def test_self_collision_pairs(mobile, fixed):
    def names(robot):
        return {frozenset((robot.link_names[i], robot.link_names[j])) for i, j in robot.self_collision_pairs}

    m = names(mobile)
    for a, b in [("base_box", "base_link"), ("base_link", "shoulder_link"), ("upper_arm_link", "forearm_link"),
                 ("wrist_3_link", "flashlight"), ("base_box", "shoulder_link"), ("wrist_2_link", "flashlight"),
                 ("base_link", "upper_arm_link")]:
        assert frozenset((a, b)) not in m
    for a, b in [("base_box", "upper_arm_link"), ("base_box", "flashlight"), ("shoulder_link", "forearm_link"),
                 ("upper_arm_link", "wrist_1_link"), ("forearm_link", "wrist_2_link"), ("base_link", "flashlight")]:
        assert frozenset((a, b)) in m
    assert names(fixed) == {p for p in m if "base_box" not in p}
    assert np.all(mobile.self_collision_pairs[:, 0] < mobile.self_collision_pairs[:, 1])


def _bvh(v, f):
    import coal

    m = coal.BVHModelOBBRSS()
    m.beginModel(len(f), len(v))
    m.addVertices(np.asarray(v, dtype=np.float64))
    m.addTriangles(np.asarray(f, dtype=np.int64))
    m.endModel()
    return m


def _tf(T):
    import coal

    return coal.Transform3s(np.ascontiguousarray(T[:3, :3]), np.ascontiguousarray(T[:3, 3]))


def _joints_between(robot, a, b):
    """Chain joints (index, q index) strictly between the frames of links a and b."""
    fa, fb = sorted((int(robot.link_frame[a]), int(robot.link_frame[b])))
    return [j for j in range(fa, fb) if robot.chain_qidx[j] >= 0]


def _shipped_excluded_pairs():
    """(robot, pair) for every shipped robot's ``collision.excluded_pairs`` that is claimed never to meet (the base -
    upper arm pairs are the other kind: test_upper_arm_meets_base_link_only_through_the_base_box)."""
    from vistamp_ros.paths import config_dir
    from vistamp_ros.robot.spec import read_spec

    out = []
    for path in sorted((config_dir() / "robots").glob("*.yaml")):
        for pair in read_spec(path).excluded_pairs:
            if "upper_arm_link" not in pair:
                out.append(pytest.param(path.stem, pair, id=f"{path.stem}-{pair[0]}-{pair[1]}"))
    return out


@pytest.mark.parametrize("name, pair", _shipped_excluded_pairs())
def test_excluded_pairs_never_meet(name, pair):
    """Exact mesh distance over a 3-degree grid of the joints between the links stays above the most the meshes
    can move between grid points: |dq| <= h/2 per joint, a point at distance <= rho_k from joint k's axis point moves
    <= rho_k |dq_k|, rho_k <= |o_k - o_last| + max_p |p - o_last| (o_last: the last joint's axis point)."""
    import coal

    from vistamp_ros.robot import load_robot

    robot = load_robot(name)
    a, b = (robot.link_names.index(n) for n in pair)
    joints = _joints_between(robot, a, b)
    assert 1 <= len(joints) <= 2
    h = np.deg2rad(3.0)
    grid = np.arange(-np.pi, np.pi, h)
    axes = np.meshgrid(*[grid] * len(joints), indexing="ij")
    Q = np.zeros((axes[0].size, robot.dof))
    for ax, j in zip(axes, joints):
        Q[:, robot.chain_qidx[j]] = ax.ravel()
    P = K.link_poses_batch(robot, Q)
    F = K.frame_poses_batch(robot, Q[:1], [j + 1 for j in joints])[0]  # child frames: joint axis points at q
    moving = b  # the link farther down the chain
    vb = robot.link_meshes[moving][0]
    Tb = P[0, moving]
    pts = vb @ Tb[:3, :3].T + Tb[:3, 3]
    o_last = F[-1, :3, 3]
    r_last = np.linalg.norm(pts - o_last, axis=1).max()
    rho = [np.linalg.norm(F[k, :3, 3] - o_last) + r_last for k in range(len(joints))]
    bound = h / 2 * sum(rho)
    ga, gb = _bvh(*robot.link_meshes[a]), _bvh(*robot.link_meshes[b])
    dmin = min(
        coal.distance(ga, _tf(P[n, a]), gb, _tf(P[n, b]), coal.DistanceRequest(), coal.DistanceResult()) for n in range(len(Q))
    )
    assert dmin > bound, (pair, dmin, bound)


def test_upper_arm_meets_base_link_only_through_the_base_box(mobile):
    """Where base_link and upper_arm meshes come within 5 mm (pan x lift grid, 4 degrees), the upper arm already
    intersects the base box, which is checked against it."""
    import coal

    I = {n: i for i, n in enumerate(mobile.link_names)}
    grid = np.arange(-np.pi, np.pi, np.deg2rad(4.0))
    a, b = np.meshgrid(grid, grid, indexing="ij")
    Q = np.zeros((a.size, mobile.dof))
    Q[:, 3], Q[:, 4] = a.ravel(), b.ravel()
    P = K.link_poses_batch(mobile, Q)
    g = {n: _bvh(*mobile.link_meshes[I[n]]) for n in ("base_box", "base_link", "upper_arm_link")}
    near = 0
    for n in range(len(Q)):
        d = coal.distance(g["base_link"], _tf(P[n, I["base_link"]]), g["upper_arm_link"], _tf(P[n, I["upper_arm_link"]]),
                          coal.DistanceRequest(), coal.DistanceResult())
        if d < 0.005:
            near += 1
            hit = coal.collide(g["base_box"], _tf(P[n, I["base_box"]]), g["upper_arm_link"], _tf(P[n, I["upper_arm_link"]]),
                               coal.CollisionRequest(), coal.CollisionResult())
            assert hit > 0, Q[n, 3:5]
    assert near > 0
