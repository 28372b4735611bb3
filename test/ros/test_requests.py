"""vistamp_ros.ros.requests: validation + conversion of PlanToIlluminate requests (pure, no node, no DDS)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from sensor_msgs.msg import JointState, PointCloud2, PointField
from vistamp_msgs.srv import PlanToIlluminate

from vistamp_ros.geometry.enclosing_sphere import minimum_enclosing_sphere
from vistamp_ros.geometry.primitives import Sphere
from vistamp_ros.planning.problem import MIN_TIME_LIMIT
from vistamp_ros.planning.status import Status
from vistamp_ros.ros import conversions as conv
from vistamp_ros.ros.requests import (BASE_JOINTS, JointStateCache, ParsedRequest, RequestConfig, RequestError,
                                      parse_request, scene_start_base)

UR = ("shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint", "wrist_1_joint", "wrist_2_joint", "wrist_3_joint")
MOBILE = (*BASE_JOINTS, *UR)
PLANNERS = ("fov_prm", "fov_rrt", "prm", "rrt", "vir")
SCENE_BASE = (3.6, 0.0, math.pi)
Q_ARM = np.array([0.0, -1.5708, 1.5708, 0.0, 1.5708, 0.0])

FIXED = RequestConfig(joint_names=UR, n_base=0, planners=PLANNERS, default_planner="fov_prm")
MOB = RequestConfig(joint_names=MOBILE, n_base=3, planners=PLANNERS, default_planner="fov_prm",
                    scene_start_base=SCENE_BASE)


def request(center=(1.0, 0.5, 0.6), radius=0.1, frame="world", start=None, **kw) -> PlanToIlluminate.Request:
    req = PlanToIlluminate.Request(**kw)
    req.target = conv.sphere_to_msg(Sphere(center, radius), frame_id=frame) if np.isfinite(
        np.asarray(center, float)).all() else _raw_target(center, radius, frame)
    if start is not None:
        req.start_state = start
    return req


def _raw_target(center, radius, frame):
    t = conv.sphere_to_msg(Sphere((0, 0, 0), 1.0), frame_id=frame)
    t.center.x, t.center.y, t.center.z = (float(v) for v in center)
    t.radius = float(radius)
    return t


def js(names, positions, **kw) -> JointState:
    return JointState(name=list(names), position=[float(p) for p in positions], **kw)


def fixed_start(q=Q_ARM, prefix=""):
    return js([prefix + n for n in UR], q)


def ok(result) -> ParsedRequest:
    assert isinstance(result, ParsedRequest), result
    return result


def err(result, status: Status, *fragments: str) -> RequestError:
    assert isinstance(result, RequestError), result
    assert result.status == status, (result.status.name, result.message)
    for f in fragments:
        assert f in result.message, result.message
    return result


# ------------------------------------------------------------------------------------------------------ basics

def test_good_request_with_explicit_start_and_defaults():
    r = ok(parse_request(request(start=fixed_start(), seed=7), FIXED))
    # the defaults are resolved here, at the edge: the planning core gets plain values
    assert r.planner == "fov_prm" and r.alpha == FIXED.default_alpha == 0.75 and r.seed == 7 and not r.execute
    assert r.time_limit == FIXED.default_time_limit == 12.0
    custom = RequestConfig(joint_names=UR, default_alpha=0.6, default_time_limit=3.0, default_planner="rrt")
    r = ok(parse_request(request(start=fixed_start()), custom))
    assert (r.planner, r.alpha, r.time_limit) == ("rrt", 0.6, 3.0)
    np.testing.assert_array_equal(r.start_q, Q_ARM)
    np.testing.assert_array_equal(r.target.center, [1.0, 0.5, 0.6])
    assert r.target.radius == 0.1 and r.start_source == "request" and r.target_source == "target"

    r = ok(parse_request(request(start=fixed_start(), planner="fov_rrt", min_visible_fraction=1.0, time_limit=5.0,
                                 execute=True), FIXED))
    assert (r.planner, r.alpha, r.time_limit, r.execute) == ("fov_rrt", 1.0, 5.0, True)


def test_start_joints_by_name_any_order_extras_ignored_prefix_accepted():
    order = [3, 0, 5, 1, 4, 2]
    state = js([UR[i] for i in order] + ["gripper_joint"], [Q_ARM[i] for i in order] + [9.0])
    np.testing.assert_array_equal(ok(parse_request(request(start=state), FIXED)).start_q, Q_ARM)
    prefixed = RequestConfig(joint_names=UR, arm_prefix="ur_")
    np.testing.assert_array_equal(ok(parse_request(request(start=fixed_start(prefix="ur_")), prefixed)).start_q,
                                  Q_ARM)
    np.testing.assert_array_equal(ok(parse_request(request(start=fixed_start()), prefixed)).start_q, Q_ARM)


@pytest.mark.parametrize("frame", ["", "world", "/world"])
def test_planning_frame_accepted(frame):
    ok(parse_request(request(frame=frame, start=fixed_start()), FIXED))


@pytest.mark.parametrize("frame", ["camera", "World", "map", "world/"])
def test_other_frame_without_transforms_is_a_transform_failure(frame):
    err(parse_request(request(frame=frame, start=fixed_start()), FIXED), Status.FRAME_TRANSFORM_FAILURE,
        f"'{frame}'", "'world'")
    # with a frame graph that does not know the frame: the same code, both frames named
    err(parse_request(request(frame=frame, start=fixed_start()), FIXED, frames=_camera_graph()[0]),
        Status.FRAME_TRANSFORM_FAILURE, f"'{frame}'", "'world'", "known frames")


def _camera_graph():
    from vistamp_ros.ros.tf_buffer import FrameGraph

    graph = FrameGraph()
    m = np.eye(4)
    m[:3, :3] = [[0, 0, 1], [-1, 0, 0], [0, -1, 0]]  # a camera at (-0.6, 0, 1.9) looking along world +x
    m[:3, 3] = [-0.6, 0.0, 1.9]
    graph.set_transform("world", "zed_left_camera_frame", m)
    return graph, m


def test_target_and_cloud_in_the_camera_frame_are_transformed():
    graph, m = _camera_graph()
    p_world = np.array([1.0, 0.5, 0.6])
    p_cam = np.linalg.solve(m, np.r_[p_world, 1.0])[:3]
    r = ok(parse_request(request(center=p_cam, frame="zed_left_camera_frame", start=fixed_start()), FIXED,
                         frames=graph))
    np.testing.assert_allclose(r.target.center, p_world, atol=1e-12)
    assert r.target.radius == pytest.approx(0.1) and "zed_left_camera_frame" in r.target_source
    rng = np.random.default_rng(1)
    pts_world = p_world + rng.uniform(-0.05, 0.05, (50, 3))
    pts_cam = (pts_world - m[:3, 3]) @ m[:3, :3]
    req = request(start=fixed_start())
    req.target_cloud = conv.cloud_from_points(pts_cam, frame_id="zed_left_camera_frame", dtype=np.float64)
    cloud = ok(parse_request(req, FIXED, frames=graph))
    from vistamp_ros.geometry.enclosing_sphere import minimum_enclosing_sphere

    want = minimum_enclosing_sphere(pts_world)
    np.testing.assert_allclose(cloud.target.center, want.center, atol=1e-9)
    assert cloud.target.radius == pytest.approx(want.radius, abs=1e-9)


@pytest.mark.parametrize("center,radius,fragment", [
    ((math.nan, 0, 1), 0.1, "not finite"), ((0, math.inf, 1), 0.1, "not finite"), ((0, 0, -math.inf), 0.1, "finite"),
    ((1, 0, 1), 0.0, ">= 0.001"), ((1, 0, 1), -0.2, ">= 0.001"), ((1, 0, 1), math.nan, ">= 0.001"),
    ((1, 0, 1), math.inf, ">= 0.001"), ((1, 0, 1), 5e-324, ">= 0.001"),
    ((1, 0, 1), 2.5, "absurdly large"), ((1, 0, 1), 1e300, "absurdly large")])
def test_bad_target_is_invalid_target(center, radius, fragment):
    err(parse_request(request(center=center, radius=radius, start=fixed_start()), FIXED), Status.INVALID_TARGET,
        fragment)


@pytest.mark.parametrize("planner", ["astar", "FOV_PRM", "fov-prm", "rrt*"])
def test_unknown_planner(planner):
    err(parse_request(request(start=fixed_start(), planner=planner), FIXED), Status.UNKNOWN_PLANNER, planner,
        "fov_rrt")


@pytest.mark.parametrize("alpha", [-0.01, 1.0000001, 2.0, math.nan, math.inf, -math.inf])
def test_bad_alpha(alpha):
    err(parse_request(request(start=fixed_start(), min_visible_fraction=alpha), FIXED), Status.INVALID_ALPHA,
        "min_visible_fraction")


@pytest.mark.parametrize("limit", [-1.0, -1e-9, math.nan, math.inf, 600.5, 1e12])
def test_bad_time_limit(limit):
    err(parse_request(request(start=fixed_start(), time_limit=limit), FIXED), Status.INVALID_TIME_LIMIT,
        "time_limit")


def test_checks_run_in_documented_order():
    bad_everything = request(center=(math.nan, 0, 0), radius=-1, frame="camera", planner="astar",
                             min_visible_fraction=3.0, time_limit=-1.0, start=js(UR, [0.0] * 5))
    err(parse_request(bad_everything, FIXED), Status.UNKNOWN_PLANNER)
    bad_everything.planner = "rrt"
    err(parse_request(bad_everything, FIXED), Status.INVALID_ALPHA)
    bad_everything.min_visible_fraction = 0.0
    err(parse_request(bad_everything, FIXED), Status.INVALID_TIME_LIMIT)
    bad_everything.time_limit = 0.0
    err(parse_request(bad_everything, FIXED), Status.FRAME_TRANSFORM_FAILURE)
    bad_everything.target.header.frame_id = ""
    err(parse_request(bad_everything, FIXED), Status.INVALID_TARGET)
    bad_everything.target = conv.sphere_to_msg(Sphere((1, 1, 1), 0.2))
    err(parse_request(bad_everything, FIXED), Status.INVALID_JOINT_STATE, "6 names but 5 positions")


# --------------------------------------------------------------------------------------------------------- cloud

def test_cloud_gives_minimum_enclosing_sphere_of_finite_points():
    rng = np.random.default_rng(3)
    pts = np.array([0.5, 0.2, 1.0]) + rng.uniform(-0.1, 0.1, size=(500, 3))
    pts[::10] = np.nan
    req = request(radius=0.0, start=fixed_start())  # the sphere is ignored when a cloud is given
    req.target_cloud = conv.cloud_from_points(pts, frame_id="world", dtype=np.float64)
    r = ok(parse_request(req, FIXED))
    ref = minimum_enclosing_sphere(pts[np.isfinite(pts).all(axis=1)])
    np.testing.assert_allclose(r.target.center, ref.center, atol=1e-12)
    assert r.target.radius == pytest.approx(ref.radius, abs=1e-12)
    assert r.target_source == "cloud of 450 points"


def test_one_point_cloud_gets_a_minimum_radius():
    req = request(start=fixed_start())
    req.target_cloud = conv.cloud_from_points(np.array([[1.0, 0.0, 0.8]]), frame_id="")
    r = ok(parse_request(req, FIXED))
    assert r.target.radius == FIXED.min_cloud_radius and "raised" in r.target_source


def _cloud(kind: str) -> PointCloud2:
    pts = np.array([[1.0, 0.0, 0.8], [1.1, 0.1, 0.9]])
    if kind == "empty":
        c = conv.cloud_from_points(np.zeros((0, 3)), frame_id="world")
    elif kind == "nan_only":
        c = conv.cloud_from_points(np.full((40, 3), np.nan), frame_id="world")
    elif kind == "no_z":
        c = conv.cloud_from_points(pts, frame_id="world")
        c.fields = [f for f in c.fields if f.name != "z"]
    elif kind == "int_fields":
        c = conv.cloud_from_points(pts, frame_id="world")
        c.fields = [PointField(name=f.name, offset=f.offset, datatype=PointField.INT32, count=1) for f in c.fields]
    elif kind == "intensity_instead_of_z":
        c = conv.cloud_from_points(pts, frame_id="world")
        c.fields[2].name = "intensity"
    elif kind == "short_data":
        c = conv.cloud_from_points(pts, frame_id="world")
        c.data = bytes(c.data)[:-3]
    elif kind == "huge":
        c = conv.cloud_from_points(np.array([[-4.0, 0, 1], [4.0, 0, 1]]), frame_id="world")
    elif kind == "wrong_frame":
        c = conv.cloud_from_points(pts, frame_id="zed_left_camera_frame")
    else:
        raise AssertionError(kind)
    return c


@pytest.mark.parametrize("kind,status,fragment", [
    ("empty", Status.INVALID_POINT_CLOUD, "empty"),
    ("nan_only", Status.INVALID_POINT_CLOUD, "no finite point"),
    ("no_z", Status.INVALID_POINT_CLOUD, "'z'"),
    ("int_fields", Status.INVALID_POINT_CLOUD, "INT32"),
    ("intensity_instead_of_z", Status.INVALID_POINT_CLOUD, "'z'"),
    ("short_data", Status.INVALID_POINT_CLOUD, "bytes"),
    ("huge", Status.INVALID_TARGET, "exceeds the maximum"),
    ("wrong_frame", Status.FRAME_TRANSFORM_FAILURE, "zed_left_camera_frame"),
])
def test_bad_clouds(kind, status, fragment):
    req = request(start=fixed_start())  # a valid sphere: the broken cloud must not fall back to it
    req.target_cloud = _cloud(kind)
    err(parse_request(req, FIXED), status, fragment)


def test_default_cloud_means_no_cloud():
    assert isinstance(parse_request(request(start=fixed_start()), FIXED), ParsedRequest)


# ------------------------------------------------------------------------------------------------- joint states

@pytest.mark.parametrize("state,fragment", [
    (js(UR, [0.0] * 5), "6 names but 5 positions"),
    (js(UR[:5], [0.0] * 5), "lacks joint wrist_3_joint"),
    (js(UR[1:4], [0.0] * 3), "lacks joints shoulder_pan_joint, wrist_2_joint, wrist_3_joint"),
    (js([*UR, UR[0]], [0.0] * 7), "twice"),
    (js(UR, [0.0, math.nan, 0, 0, 0, 0]), "non-finite"),
    (js(UR, [0.0] * 6, velocity=[0.0] * 4), "4 velocity"),
    (js(UR, [0.0] * 6, effort=[0.0] * 7), "7 effort"),
    (js([], [0.0] * 6), "0 names but 6 positions"),
])
def test_bad_start_state(state, fragment):
    err(parse_request(request(start=state), FIXED), Status.INVALID_JOINT_STATE, fragment)


def test_joint_states_topic_start():
    cache = JointStateCache()
    err(parse_request(request(), FIXED, cache), Status.NO_START_STATE, "no /joint_states")
    err(parse_request(request(), FIXED, None), Status.NO_START_STATE)
    assert cache.update(js(UR[:5], [0.0] * 5)) is None  # well formed, but not all joints
    err(parse_request(request(), FIXED, cache), Status.INVALID_JOINT_STATE, "lacks joint wrist_3_joint")
    assert cache.update(js(UR[5:], [0.25])) is None  # a second publisher completes it (merged by name)
    r = ok(parse_request(request(), FIXED, cache))
    assert r.start_source == "/joint_states" and r.start_q[5] == 0.25
    assert "6 names but 2 positions" in cache.update(js(UR, [0.0, 1.0]))  # malformed newest message wins
    err(parse_request(request(), FIXED, cache), Status.INVALID_JOINT_STATE, "6 names but 2 positions")
    cache.update(fixed_start())
    np.testing.assert_array_equal(ok(parse_request(request(), FIXED, cache)).start_q, Q_ARM)
    assert cache.n_messages == 4


def test_mobile_base_from_state_last_known_or_scene_start():
    full = js(MOBILE, [1.0, 2.0, 0.5, *Q_ARM])
    np.testing.assert_array_equal(ok(parse_request(request(start=full), MOB)).start_q, [1.0, 2.0, 0.5, *Q_ARM])
    # arm only, nothing known: the scene's start state's base
    r = ok(parse_request(request(start=fixed_start()), MOB, JointStateCache()))
    np.testing.assert_array_equal(r.start_q, [*SCENE_BASE, *Q_ARM])
    assert "scene's start state" in r.start_source
    # a base seen on /joint_states (its own publisher) is preferred
    cache = JointStateCache()
    cache.update(js(BASE_JOINTS, [-1.0, 0.5, 0.1]))
    r = ok(parse_request(request(start=fixed_start()), MOB, cache))
    np.testing.assert_array_equal(r.start_q[:3], [-1.0, 0.5, 0.1])
    assert "last one on /joint_states" in r.start_source
    cache.update(fixed_start())
    r = ok(parse_request(request(), MOB, cache))
    np.testing.assert_array_equal(r.start_q, [-1.0, 0.5, 0.1, *Q_ARM])
    # partial base: ambiguous
    err(parse_request(request(start=js([*UR, "base_x"], [*Q_ARM, 1.0])), MOB), Status.INVALID_JOINT_STATE,
        "base_y, base_yaw")
    # no fallback allowed
    strict = RequestConfig(joint_names=MOBILE, n_base=3, base_fallback="none", scene_start_base=SCENE_BASE)
    err(parse_request(request(start=fixed_start()), strict, cache), Status.INVALID_JOINT_STATE, "no base joints")
    last_only = RequestConfig(joint_names=MOBILE, n_base=3, base_fallback="last", scene_start_base=SCENE_BASE)
    err(parse_request(request(start=fixed_start()), last_only, JointStateCache()), Status.INVALID_JOINT_STATE)
    np.testing.assert_array_equal(ok(parse_request(request(start=fixed_start()), last_only, cache)).start_q[:3],
                                  [-1.0, 0.5, 0.1])


def test_scene_start_base_of_builtin_scene():
    from vistamp_ros.scene.loader import load_scene

    assert scene_start_base(load_scene("double_room"), "ur5_mobile", 3) == pytest.approx(SCENE_BASE, abs=1e-9)
    assert scene_start_base(load_scene("ur5_cell"), "ur5_fixed", 0) is None


def test_bad_config_rejected():
    with pytest.raises(ValueError, match="base_fallback"):
        RequestConfig(joint_names=UR, base_fallback="guess")
    with pytest.raises(ValueError, match="first joints"):
        RequestConfig(joint_names=UR, n_base=3)
    with pytest.raises(ValueError, match="default planner"):
        RequestConfig(joint_names=UR, default_planner="astar")


# ------------------------------------------------------------------------------------------ property: fuzzing

FLOATS = st.one_of(st.floats(allow_nan=True, allow_infinity=True, width=64),
                   st.sampled_from([0.0, -0.0, 0.5, 1.0, 1.0000001, -1e-9, 2.0, 600.0, 601.0]))
FRAMES = st.sampled_from(["", "world", "/world", "", "world", "camera", "World", "map"])
# Mostly valid values, so that the later checks (target, cloud, start) are reached often too.
ALPHAS = st.one_of(st.sampled_from([0.0, 0.5, 0.75, 1.0]), st.floats(0.0, 1.0), FLOATS)
LIMITS = st.one_of(st.sampled_from([0.0, 0.005, 0.01, 1.0, 12.0, 600.0]), st.floats(0.0, 600.0), FLOATS)
COORDS = st.one_of(st.floats(-6.0, 6.0), st.floats(-6.0, 6.0), FLOATS)
RADII = st.one_of(st.floats(0.001, 2.0), st.sampled_from([0.1, 2.0, 2.0000001, 0.0, -0.1]), FLOATS)


@st.composite
def clouds(draw):
    kind = draw(st.sampled_from(["none", "none", "good", "empty", "nan_only", "no_z", "int_fields", "short_data",
                                 "huge", "wrong_frame", "random", "one_point"]))
    if kind == "none":
        return PointCloud2()
    if kind == "good":
        return conv.cloud_from_points(np.array([[1.0, 0.0, 0.8], [1.1, 0.1, 0.9]]), frame_id=draw(FRAMES))
    if kind == "random":
        n = draw(st.integers(1, 30))
        vals = draw(st.lists(st.floats(allow_nan=True, allow_infinity=True, width=32), min_size=3 * n,
                             max_size=3 * n))
        return conv.cloud_from_points(np.asarray(vals, dtype=np.float64).reshape(n, 3), frame_id=draw(FRAMES),
                                      dtype=draw(st.sampled_from([np.float32, np.float64])))
    if kind == "one_point":
        return conv.cloud_from_points(np.array([[0.2, 0.3, 0.4]]), frame_id="world")
    return _cloud(kind)


@st.composite
def start_states(draw, names):
    kind = draw(st.sampled_from(["empty", "good", "shuffled", "missing", "mismatch", "nan", "dup", "velocity",
                                 "arm_only", "partial_base", "random"]))
    q = [draw(st.floats(-3.0, 3.0)) for _ in names]
    if kind == "empty":
        return JointState()
    if kind == "good":
        return js(names, q)
    if kind == "shuffled":
        perm = draw(st.permutations(range(len(names))))
        return js([names[i] for i in perm] + ["extra"], [q[i] for i in perm] + [1.0])
    if kind == "missing":
        k = draw(st.integers(0, len(names) - 1))
        return js(names[:k] + names[k + 1:], q[:k] + q[k + 1:])
    if kind == "mismatch":
        return js(names, q[: draw(st.integers(0, len(names) - 1))])
    if kind == "nan":
        q[draw(st.integers(0, len(names) - 1))] = draw(st.sampled_from([math.nan, math.inf, -math.inf]))
        return js(names, q)
    if kind == "dup":
        return js([*names, names[0]], [*q, 0.0])
    if kind == "velocity":
        return js(names, q, velocity=[0.0] * draw(st.integers(1, len(names) + 3)))
    if kind == "arm_only":
        return js(UR, q[-6:])
    if kind == "partial_base":
        return js(["base_x", *UR], [0.0, *q[-6:]])
    n = draw(st.integers(0, 12))
    return js(draw(st.lists(st.sampled_from([*MOBILE, "x", ""]), min_size=n, max_size=n)),
              draw(st.lists(FLOATS, min_size=0, max_size=12)))


@st.composite
def cases(draw):
    cfg = draw(st.sampled_from([FIXED, MOB]))
    req = PlanToIlluminate.Request()
    req.planner = draw(st.sampled_from(["", "fov_prm", "fov_rrt", "prm", "rrt", "vir", "", "fov_rrt", "astar",
                                        " FOV_PRM", "x" * 64]))
    req.min_visible_fraction = draw(ALPHAS)
    req.time_limit = draw(LIMITS)
    req.execute = draw(st.booleans())
    req.seed = draw(st.integers(-2**63, 2**63 - 1))
    req.target = _raw_target([draw(COORDS) for _ in range(3)], draw(RADII), draw(FRAMES))
    req.target_cloud = draw(clouds())
    req.start_state = draw(start_states(cfg.joint_names))
    cache = JointStateCache()
    for _ in range(draw(st.integers(0, 3))):
        cache.update(draw(start_states(cfg.joint_names)))
    return cfg, req, draw(st.sampled_from([cache, None]))


@settings(max_examples=400, deadline=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
@given(cases())
def test_random_requests_always_get_an_answer_with_a_code(case):
    cfg, req, cache = case
    result = parse_request(req, cfg, cache)  # must not raise
    assert isinstance(result, (ParsedRequest, RequestError))
    planner_ok = (req.planner.strip() or cfg.default_planner) in cfg.planners
    alpha_ok = math.isfinite(req.min_visible_fraction) and 0.0 <= req.min_visible_fraction <= 1.0
    time_ok = math.isfinite(req.time_limit) and (req.time_limit == 0.0
                                                 or MIN_TIME_LIMIT <= req.time_limit <= cfg.max_time_limit)
    if isinstance(result, RequestError):
        assert isinstance(result.status, Status) and result.status != Status.SUCCESS
        assert result.status != Status.INTERNAL_ERROR, result.message  # every input here has a specific code
        assert result.message
        expected_first = (None if planner_ok else Status.UNKNOWN_PLANNER) or (
            None if alpha_ok else Status.INVALID_ALPHA) or (None if time_ok else Status.INVALID_TIME_LIMIT)
        if expected_first is not None:
            assert result.status == expected_first, (result.status.name, result.message)
        return
    assert planner_ok and alpha_ok and time_ok
    assert result.planner in cfg.planners
    assert 0.0 < result.alpha <= 1.0 and (result.alpha == req.min_visible_fraction or req.min_visible_fraction == 0)
    assert 0.0 < result.time_limit <= cfg.max_time_limit
    assert result.start_q.shape == (len(cfg.joint_names),) and np.isfinite(result.start_q).all()
    c, r = result.target.center, result.target.radius
    assert np.isfinite(c).all() and 0.0 < r <= cfg.max_radius
    assert result.execute == req.execute and result.seed == req.seed
