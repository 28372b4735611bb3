"""The planning session end to end, every planner on the real robot models, scenes, checkers and occluder (no mocks).

Known-feasible queries: targets right in front of (or a short move away from) the scene's start beam, so every
planner can solve them within the limits below; the checks are on what comes back (verified, deterministic, honest
failures), not on speed.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from vistamp_ros.geometry.primitives import Sphere
from vistamp_ros.planning.algorithms.vi_tree import VITreeOptions
from vistamp_ros.planning.registry import PLANNERS
from vistamp_ros.planning.session import PlanningSession, SessionOptions
from vistamp_ros.planning.status import Status
from vistamp_ros.planning.verify import reference_visible_fraction, verify_plan
from vistamp_ros.visibility.fov import visible_fraction_exact
from vistamp_ros.robot.kinematics import flashlight_ray
from vistamp_ros.robot.model import load_robot
from vistamp_ros.scene.loader import load_scene

FAST_TREE = VITreeOptions(n_samples=300, min_side=0.3)


def _session(scene_name: str, tmp_path=None) -> PlanningSession:
    scene = load_scene(scene_name)
    robot = load_robot(scene.default_robot)
    return PlanningSession(robot, scene, cache_dir=tmp_path, options=SessionOptions(vi_tree=FAST_TREE))


@pytest.fixture(scope="module")
def tiny():
    return _session("tiny")


def _ahead_target(session: PlanningSession, distance: float, lateral: float = 0.0, radius: float = 0.08) -> Sphere:
    """A target `distance` m along the start beam, shifted sideways by `lateral` m (so it is not yet seen)."""
    start = next(iter(session.scene.start_states.values())).q
    apex, axis = flashlight_ray(session.robot, start)
    side = np.cross(axis, [0.0, 0.0, 1.0])
    side /= np.linalg.norm(side)
    return Sphere(apex + distance * axis + lateral * side, radius), start


def _exact_fraction(session: PlanningSession, q, target: Sphere) -> float:
    return visible_fraction_exact(session.world.beam(q), target, session.world.occluder)


def _assert_verified(session: PlanningSession, result, target: Sphere, start: np.ndarray, alpha: float = 0.75):
    assert result.status == Status.SUCCESS, result.message
    np.testing.assert_allclose(result.path[0], start, atol=1e-9)
    np.testing.assert_array_equal(result.goal, result.path[-1])
    verdict = verify_plan(session.robot, session.scene, session.world.exact, result.path, target, alpha, session.fov)
    assert verdict.ok, verdict.message
    apex, axis = flashlight_ray(session.robot, result.goal)
    assert reference_visible_fraction(apex, axis, session.fov, target, session.scene) >= alpha
    assert result.visible_fraction >= alpha


@pytest.mark.parametrize("planner", PLANNERS)
def test_every_planner_solves_a_feasible_query_in_tiny(tiny, planner):
    target, start = _ahead_target(tiny, 1.2, lateral=0.9)
    result = tiny.plan(start, target, planner, 0.75, time_limit=30.0, seed=3)
    _assert_verified(tiny, result, target, start)


@pytest.mark.parametrize("planner", ["fov_rrt", "rrt", "fov_prm"])
def test_same_seed_same_plan(planner):
    target = None
    paths = []
    for _ in range(2):
        session = _session("tiny")  # fresh session: the roadmap starts empty both times
        target, start = _ahead_target(session, 1.2, lateral=0.9)
        result = session.plan(start, target, planner, 0.75, time_limit=30.0, seed=11)
        assert result.status == Status.SUCCESS, result.message
        paths.append(result.path)
    np.testing.assert_array_equal(paths[0], paths[1])


def test_a_negative_seed_is_a_seed_like_any_other(tiny):
    from vistamp_ros.planning.session import seed_key

    target, start = _ahead_target(tiny, 1.2, lateral=0.9)
    result = tiny.plan(start, target, "fov_rrt", 0.75, time_limit=30.0, seed=-3)
    assert result.status == Status.SUCCESS, result.message
    again = tiny.plan(start, target, "fov_rrt", 0.75, time_limit=30.0, seed=2**64 - 3)  # the same generator seed
    np.testing.assert_array_equal(result.path, again.path)
    assert len({seed_key(s) for s in (-1, 0, 1, -(2**63), 2**63 - 1)}) == 5


def test_unseeable_target_fails_cleanly_at_the_time_limit():
    """A ball sealed inside a hollow box: the centre is free, but no ray reaches it. Never a false success."""
    scene = load_scene("tiny")
    c = np.array([0.6, -1.2, 1.2])
    t = 0.02
    lo, hi = c - 0.2, c + 0.2
    plates = []
    for axis in range(3):
        for side in (0, 1):
            plo, phi = lo.copy(), hi.copy()
            if side == 0:
                phi[axis] = lo[axis] + t
            else:
                plo[axis] = hi[axis] - t
            plates.append([plo, phi])
    boxes = np.concatenate([scene.boxes, np.asarray(plates)])
    sealed = dataclasses.replace(scene, boxes=boxes, box_names=scene.box_names + tuple(f"seal{i}" for i in range(6)))
    robot = load_robot(scene.default_robot)
    session = PlanningSession(robot, sealed, options=SessionOptions(vi_tree=FAST_TREE))
    start = next(iter(scene.start_states.values())).q
    for planner in ("fov_rrt", "fov_prm"):
        session.prebuild(planner)  # the VI-tree, outside the query's clock
        result = session.plan(start, Sphere(c, 0.1), planner, 0.75, time_limit=2.0, seed=1)
        assert result.status == Status.TIMED_OUT, (planner, result.status, result.message)
        assert len(result.path) == 0
        assert result.stats["time_build"] < 0.01  # prebuilt: nothing left to build in the query
        # the message says how close it came: no beam sees into the sealed box
        assert "no beam tried lit even 0.60 of the target" in result.message, result.message


@pytest.mark.parametrize("planner, seed", [("fov_rrt", 0), ("fov_rrt", 1), ("fov_prm", 1), ("fov_prm", 2),
                                           ("fov_rrt_connect", 0), ("fov_rrt_connect", 1)])
def test_a_start_wound_away_from_the_stow_pose_is_planned_in_its_own_sheet(double_room_session, planner, seed):
    """Starts with the shoulder lift near -2 pi (inside the limits, collision-free) cannot reach the stow pose's
    winding (the upper arm would pass through the base): FOV-RRT's goals are found in the start's winding, and
    FOV-PRM grows its roadmap there (roadmap_search.grow samples within the query's node box)."""
    session = double_room_session
    robot = session.robot
    from vistamp_ros.benchmark.problems import shoulder_wound_start

    start = np.array(next(iter(session.scene.start_states.values())).q, dtype=float)
    q = shoulder_wound_start(robot, start, session.world.exact, np.random.default_rng(seed))
    assert robot.sheet_window(q - robot.winding_offset(q)) is not None
    target = Sphere([3.6, 1.5, 0.8], 0.1)
    result = session.plan(q, target, planner, 0.75, time_limit=20.0, seed=seed)
    _assert_verified(session, result, target, q)
    assert result.stats["sheet_joints"] >= 1


def test_bad_requests_return_specific_codes(tiny):
    start = next(iter(tiny.scene.start_states.values())).q
    ok = Sphere([1.0, 0.0, 1.0], 0.1)
    cases = [
        (dict(target=Sphere([np.nan, 0, 1], 0.1)), Status.INVALID_TARGET),
        (dict(target=Sphere([1, 0, 1], -0.1)), Status.INVALID_TARGET),
        (dict(target=Sphere([50, 0, 1], 0.1)), Status.TARGET_OUTSIDE_WORKSPACE),
        (dict(planner="astar"), Status.UNKNOWN_PLANNER),
        (dict(alpha=1.5), Status.INVALID_ALPHA),
        (dict(time_limit=-1.0), Status.INVALID_TIME_LIMIT),
        (dict(start_q=start + 10.0), Status.START_STATE_OUT_OF_BOUNDS),
    ]
    for kwargs, code in cases:
        args = dict(start_q=start, target=ok, planner="fov_rrt", alpha=0.75, time_limit=5.0)
        args.update(kwargs)
        assert tiny.plan(**args).status == code, kwargs
    # a hair outside the limits is clamped, not refused
    hair = start.copy()
    hair[-1] = tiny.robot.upper[-1] + 5e-4
    target, _ = _ahead_target(tiny, 1.2)
    result = tiny.plan(hair, target, "fov_rrt", 0.75, time_limit=10.0, seed=0)
    assert result.status == Status.SUCCESS, result.message
    assert result.path[0][-1] == pytest.approx(tiny.robot.upper[-1])


def test_roadmap_persists_and_later_queries_reuse_it(tmp_path):
    session = _session("tiny", tmp_path)
    start = next(iter(session.scene.start_states.values())).q
    results = []
    for i in range(3):
        target, _ = _ahead_target(session, 1.0 + 0.3 * i, lateral=0.8 - 0.4 * i)
        results.append(session.plan(start, target, "fov_prm", 0.75, time_limit=30.0, seed=i))
        assert results[-1].status == Status.SUCCESS, results[-1].message
    sizes = [r.stats["roadmap_nodes"] for r in results]
    assert sizes == sorted(sizes)  # aggregated, never reset
    written = session.save()
    assert {p.name for p in written} >= {"vi_tree.npz", "roadmap_fov_prm.npz"}
    reloaded = _session("tiny", tmp_path)
    assert reloaded.roadmap("fov_prm").n_nodes == session.roadmap("fov_prm").n_nodes
    reloaded.vi_tree()
    assert any(e.startswith("loaded VI-tree") for e in reloaded.events), reloaded.events


@pytest.fixture(scope="module", params=["double_room", "ur5_cell"])
def paper_scene(request):
    from vistamp_ros.planning.baselines.vir import VIRPlannerOptions
    from vistamp_ros.planning.baselines.vir_clusters import VIROptions

    scene = load_scene(request.param)
    robot = load_robot(scene.default_robot)
    options = SessionOptions(vi_tree=FAST_TREE, vir=VIRPlannerOptions(clusters=VIROptions(n_samples=3000)))
    return PlanningSession(robot, scene, options=options)


@pytest.mark.slow
@pytest.mark.parametrize("planner", PLANNERS)
def test_every_planner_solves_a_short_query_in_the_paper_scenes(paper_scene, planner):
    """double_room: a target 1.6 m along the corridor start beam, shifted sideways (a short motion brings it into
    the beam). ur5_cell: a small ball standing on the middle of the table, seen with the cell's 10 deg beam."""
    if paper_scene.robot.n_base:
        target, start = _ahead_target(paper_scene, 1.6, lateral=0.35, radius=0.08)
    else:
        table = paper_scene.scene.target_regions["table"]
        centre = 0.5 * (table.lo + table.hi)
        centre[2] = table.lo[2] + 0.04
        target, start = Sphere(centre, 0.04), paper_scene.scene.start_states["home"].q
    paper_scene.prebuild(planner)  # VI-tree / VIR clusters outside the query's 40 s
    result = paper_scene.plan(start, target, planner, 0.75, time_limit=40.0, seed=5)
    _assert_verified(paper_scene, result, target, start)


@pytest.fixture(scope="module")
def double_room_session():
    scene = load_scene("double_room")
    return PlanningSession(load_robot(scene.default_robot), scene, options=SessionOptions(vi_tree=FAST_TREE))


# In front of the door room's door (south corridor, facing +y into the room), arm folded as in the corridor start.
DOOR_START = np.array([-1.125, -3.2, np.pi / 2, 0.0, -1.5708, 1.5708, 0.0, 1.5708, 0.0])
# A ball above the door room's passage, 4.4 m from the start (beyond the beam's 3 m range): the robot must drive
# to the door. And a ball in the first east container, 15 cm below its rim, seen only from above it.
PASSAGE_TARGET = Sphere([-1.125, 1.2, 1.2], 0.12)
BIN_TARGET = Sphere([-0.31, -1.85, 0.85], 0.1)


@pytest.mark.slow
@pytest.mark.parametrize("planner", PLANNERS)
def test_every_planner_solves_a_door_room_query(double_room_session, planner):
    session = double_room_session
    assert session.world.exact.state_valid(DOOR_START)
    assert _exact_fraction(session, DOOR_START, PASSAGE_TARGET) < 0.75  # the start does not see it yet
    session.prebuild(planner)  # VI-tree / VIR clusters (~30 s in this room) outside the query's 40 s
    result = session.plan(DOOR_START, PASSAGE_TARGET, planner, 0.75, time_limit=40.0, seed=2)
    _assert_verified(session, result, PASSAGE_TARGET, DOOR_START)
    # out of range from the corridor: the base went into the doorway (the apex ~2.9 m away lights 77 % of the ball,
    # part of it beyond the 3 m range) or through the door
    assert result.goal[1] > -2.45 and -1.625 < result.goal[0] < -0.625


@pytest.mark.slow
@pytest.mark.parametrize("planner", ["fov_prm", "fov_rrt", "fov_rrt_connect", "vir"])
def test_visibility_planners_see_into_a_container(double_room_session, planner):
    """The uniform baselines (PRM, RRT) find no state seeing 75 % of this ball in 40 s: it is visible only from a
    thin set of beams above the container."""
    session = double_room_session
    assert _exact_fraction(session, DOOR_START, BIN_TARGET) < 0.75
    session.prebuild(planner)
    result = session.plan(DOOR_START, BIN_TARGET, planner, 0.75, time_limit=40.0, seed=2)
    _assert_verified(session, result, BIN_TARGET, DOOR_START)


def _snapshot(obj) -> dict:
    """Every attribute of ``obj``: identity, and the bytes of arrays (a query must change neither)."""
    return {k: (id(v), v.tobytes() if isinstance(v, np.ndarray) else None) for k, v in vars(obj).items()}


@pytest.mark.parametrize("planner", PLANNERS)
def test_a_query_leaves_the_world_as_it_was(tiny, planner):
    tiny.prebuild(planner)
    target, start = _ahead_target(tiny, 1.2, lateral=0.9)
    world_before, session_keys = _snapshot(tiny.world), set(vars(tiny))
    result = tiny.plan(start, target, planner, 0.75, time_limit=30.0, seed=4)
    assert result.status == Status.SUCCESS, result.message
    assert _snapshot(tiny.world) == world_before
    assert set(vars(tiny)) == session_keys  # nothing of the query is stored on the session


def test_core_takes_plain_values_no_defaults(tiny):
    target, start = _ahead_target(tiny, 1.2)
    for alpha, code in ((0.0, Status.INVALID_ALPHA), (np.nan, Status.INVALID_ALPHA)):
        assert tiny.plan(start, target, "fov_rrt", alpha, 5.0).status == code  # 0 is not "the default" here
    for limit in (0.0, 0.009, np.inf, 601.0):
        assert tiny.plan(start, target, "fov_rrt", 0.75, limit).status == Status.INVALID_TIME_LIMIT


def test_a_build_that_eats_the_limit_says_so_and_is_kept():
    session = _session("tiny")
    target, start = _ahead_target(session, 1.2, lateral=0.9)
    first = session.plan(start, target, "fov_prm", 0.75, 0.01, seed=0)  # the shortest limit: shorter than a build
    assert first.status == Status.TIMED_OUT and "building the vi_tree for fov_prm took" in first.message
    assert first.stats["time_build"] > 0.01
    second = session.plan(start, target, "fov_prm", 0.75, 30.0, seed=0)
    assert second.status == Status.SUCCESS and second.stats["time_build"] < 0.01  # the tree was kept


def _box_across(session: PlanningSession, path: np.ndarray, size: float = 0.08):
    """A cube around a wrist link where the path passes, touching neither its start nor its end (None if none)."""
    from vistamp_ros.robot.kinematics import link_poses
    from vistamp_ros.scene.objects import CollisionObject, Shape

    for seg in np.argsort(-np.linalg.norm(np.diff(path, axis=0), axis=1)):
        for t in (0.5, 0.35, 0.65):
            q = path[seg] + t * (path[seg + 1] - path[seg])
            for link in (-2, -3, 4):  # wrist 3, wrist 2, wrist 1
                pose = np.eye(4)
                pose[:3, 3] = link_poses(session.robot, q)[link, :3, 3]
                obj = {"crate": CollisionObject("crate", (Shape("box", (size,) * 3, pose),))}
                probe = PlanningSession(session.robot, session.scene, session.fov, options=session.options)
                probe.set_objects(obj)
                exact = probe.world.exact
                if exact.state_valid(path[0]) and exact.state_valid(path[-1]) and not exact.state_valid(q):
                    return obj
    return None


def test_a_runtime_obstacle_is_avoided_and_the_roadmap_repaired_not_rebuilt(tmp_path):
    scene = load_scene("ur5_cell")
    session = PlanningSession(load_robot("ur5_fixed"), scene, cache_dir=tmp_path,
                              options=SessionOptions(vi_tree=FAST_TREE))
    start = scene.start_states["home"].q
    for region in scene.target_regions.values():  # a target whose path a box can cut without touching its ends
        centre = 0.5 * (region.lo + region.hi)
        centre[2] = region.lo[2] + 0.05
        target = Sphere(centre, 0.05)
        first = session.plan(start, target, "fov_prm", 0.75, 30.0, seed=1)
        assert first.status == Status.SUCCESS, first.message
        if (objects := _box_across(session, first.path)) is not None:
            break
    assert objects is not None, "no target of the cell has a path a box can cut"
    from vistamp_ros.planning.roadmap_search import grow

    from .conftest import make_query

    grower = make_query(session.world, start=start, seed=9)
    for _ in range(20):  # a roadmap of some hundreds of nodes, as a cell's is after a few queries
        grow(grower, session.roadmap("fov_prm"), session.options.fov_prm.roadmap)
    n_before = session.roadmap("fov_prm").n_nodes
    assert n_before > 300
    report = session.set_objects(objects)
    repaired = report["roadmaps"]["fov_prm"]
    assert repaired["nodes"] == n_before and repaired["invalid_nodes"] < 0.2 * n_before  # most nodes kept
    assert not verify_plan(session.robot, session.scene, session.world.exact, first.path, target, 0.75,
                           session.fov).ok  # the old path now collides
    second = session.plan(start, target, "fov_prm", 0.75, 30.0, seed=1)
    assert second.status == Status.SUCCESS, second.message
    _assert_verified(session, second, target, start)  # verified with the box in the scene
    assert session.roadmap("fov_prm").n_nodes >= n_before
    # the box removed: the old roadmap answers again, without growing
    session.set_objects({})
    assert session.roadmap("fov_prm").node_ok.all()
    third = session.plan(start, target, "fov_prm", 0.75, 30.0, seed=1)
    assert third.status == Status.SUCCESS and third.stats["iterations"] == 0, third.message
    # the cache carries the scene version: saved with the box, loaded without it, the nodes are revalidated
    session.set_objects(objects)
    session.save()
    reloaded = PlanningSession(load_robot("ur5_fixed"), scene, cache_dir=tmp_path,
                               options=SessionOptions(vi_tree=FAST_TREE))
    roadmap = reloaded.roadmap("fov_prm")
    assert roadmap.n_nodes == session.roadmap("fov_prm").n_nodes and roadmap.node_ok.all()
    assert any("another version of the scene" in e for e in reloaded.events), reloaded.events
    assert reloaded.plan(start, target, "fov_prm", 0.75, 30.0, seed=1).status == Status.SUCCESS


@pytest.mark.parametrize("planner", ["fov_prm", "fov_rrt"])
@pytest.mark.parametrize("center, radius", [((0.876, 0.132, 1.105), 0.114), ((0.935, -0.274, 1.105), 0.117)])
def test_views_from_behind_the_base_are_found(planner, center, radius):
    """A UR3e on the cell's platform with a 10 deg beam (ur3e_fixed): the apex must stand >= r / sin 5 deg ~ 1.3 m
    from these shelf balls while the arm reaches ~0.5 m from its shoulder, so nearly every view the brute force of
    scripts/measure_goal_coverage.py finds (659 of 661, 865 of 903) has the apex behind the arm's base, the beam
    pointing forward over the arm (cell trials 2 and 8, docs/results/goal_coverage/). Both planners find one."""
    scene = load_scene("ur5_cell")
    robot = load_robot("ur3e_fixed")
    session = PlanningSession(robot, scene, options=SessionOptions(vi_tree=FAST_TREE))
    start = scene.start_states["home"].q
    target = Sphere(center, radius)
    result = session.plan(start, target, planner, 0.75, time_limit=30.0, seed=2)
    _assert_verified(session, result, target, start)
    apex, _ = flashlight_ray(robot, result.goal)
    assert apex[0] < robot.mount[0, 3], apex  # behind the base (the arm faces +x, the table)


def test_a_tree_plan_the_verifier_rejects_is_searched_again_up_to_the_bound():
    """FOV-RRT-Connect with a fast checker blind to the double room's walls (the exact checker and the verifier
    see them): from the corridor to a ball in a west container every tree it grows runs through a wall, the
    verifier rejects each plan, and the session searches again with a new tree ``max_blocked_edges`` times
    before answering INVALID_MOTION_PLAN. (Verifier rejections of real plans are rare: none in 600 plans of
    three seeds at commit 5aca291; seed 7373 trial 35 had one before e8662cd.)"""
    from vistamp_ros.benchmark.problems import generate_sim_problems
    from vistamp_ros.collision.fast import FastChecker
    from vistamp_ros.scene.model import Scene

    scene = load_scene("double_room")
    session = PlanningSession(load_robot(scene.default_robot), scene)
    session.world.fast = FastChecker(session.robot, Scene(name="empty", workspace_lo=scene.workspace_lo,
                                                          workspace_hi=scene.workspace_hi))
    trial = generate_sim_problems(session.robot, session.scene, 36, 7373).trials[35]
    result = session.plan(trial.start_rrt, trial.target, "fov_rrt_connect", 0.75, time_limit=30.0, seed=7373 + 35)
    assert result.status == Status.INVALID_MOTION_PLAN, result.message
    assert "failed independent verification" in result.message
    assert result.stats["edges_blocked"] == session.options.max_blocked_edges


def _cage(center: np.ndarray, half: float = 0.09, wall: float = 0.01) -> dict:
    """Six thin boards boxing a ball in: no beam from outside sees any of it."""
    from vistamp_ros.scene.objects import CollisionObject, Shape

    shapes = []
    for axis in range(3):
        for side in (-1.0, 1.0):
            size = np.full(3, 2.0 * half + wall)
            size[axis] = wall
            pose = np.eye(4)
            pose[:3, 3] = center
            pose[axis, 3] += side * half
            shapes.append(Shape("box", tuple(size), pose))
    return {"cage": CollisionObject("cage", tuple(shapes))}


def test_a_roadmap_goal_whose_view_the_verifier_rejects_is_dropped_and_searched_again():
    """FOV-PRM whose goal test is blind to a cage around the ball (the query's occluder is the loaded cell's; the
    verifier sees the cage): each plan ends at a roadmap node whose view the verifier rejects, and the session
    searches again without that node, ``max_blocked_edges`` times, each time to another goal, before answering
    INVALID_MOTION_PLAN. (Seed 9191 trial 79 at 300ab13: a goal the goal test put at >= 0.77 that the verifier's
    denser sample put at 0.749, and the roadmap answered at once.)"""
    scene = load_scene("ur5_cell")
    session = PlanningSession(load_robot("ur5_fixed"), scene, options=SessionOptions(vi_tree=FAST_TREE))
    centre = np.array([0.55, 0.0, 0.84])
    session.set_objects(_cage(centre))
    session.world.occluder = session.base_occluder()  # blind to the cage; collisions and the verifier see it
    start = scene.start_states["home"].q
    result = session.plan(start, Sphere(centre, 0.04), "fov_prm", 0.75, time_limit=60.0, seed=5)
    assert result.status == Status.INVALID_MOTION_PLAN, result.message
    assert "the goal sees 0.000 of the target" in result.message
    assert result.stats["edges_blocked"] == session.options.max_blocked_edges
    assert result.stats["goals_rejected"] == session.options.max_blocked_edges
