"""Both tiers on a synthetic robot (independent of robot/): agreement, floor rule, self pairs, thin boards."""

import numpy as np
import pytest
import trimesh

from vistamp_ros.collision.common import bisection_order, edge_steps
from vistamp_ros.collision.exact import ExactChecker
from vistamp_ros.collision.fast import FastChecker
from vistamp_ros.scene.model import MeshObstacle

from .synthetic import ToyRobot, toy_fk, toy_scene


def _cluttered_scene(rng):
    lo = rng.uniform([-2.5, -2.5, 0.0], [2.5, 2.5, 1.2], (25, 3))
    boxes = np.stack([lo, lo + rng.uniform(0.02, 0.5, (25, 3))], axis=1)
    spheres = np.c_[rng.uniform([-2.5, -2.5, 0.1], [2.5, 2.5, 1.0], (8, 3)), rng.uniform(0.05, 0.3, 8)]
    ico = trimesh.creation.icosphere(subdivisions=1, radius=0.3)
    meshes = [MeshObstacle(f"ico{i}", np.asarray(ico.vertices) + c, np.asarray(ico.faces))
              for i, c in enumerate(rng.uniform([-2, -2, 0.3], [2, 2, 1.0], (4, 3)))]
    return toy_scene(boxes, spheres, meshes)


def test_fast_never_misses_exact_on_toy_robot():
    rng = np.random.default_rng(0)
    robot, scene = ToyRobot(), _cluttered_scene(rng)
    fast, exact = FastChecker(robot, scene, fk=toy_fk), ExactChecker(robot, scene, fk=toy_fk)
    Q = rng.uniform(robot.lower, robot.upper, (3000, robot.dof))
    f, e = fast.states_valid(Q), exact.states_valid(Q)
    assert not np.any(f & ~e), f"{np.sum(f & ~e)} misses"
    assert 0.2 < e.mean() < 0.9  # the sample exercises both outcomes
    assert np.sum(~f & e) < 0.5 * np.sum(e)  # the cover is not absurdly loose
    np.testing.assert_array_equal([fast.state_valid(q) for q in Q[:200]], f[:200])
    assert fast.n_state_checks == 3000 + 200
    par = FastChecker(robot, scene, fk=toy_fk, parallel_threshold=1)
    np.testing.assert_array_equal(par.states_valid(Q), f)  # parallel kernel == serial kernel


def test_floor_applies_to_arm_not_to_base():
    robot, scene = ToyRobot(), toy_scene()
    fast, exact = FastChecker(robot, scene, fk=toy_fk), ExactChecker(robot, scene, fk=toy_fk)
    np.testing.assert_array_equal(fast.floor_exempt, [True, False])
    np.testing.assert_array_equal(exact.floor_exempt, [True, False])
    up = np.array([0.0, 0, 0, 0, -0.3])  # bar raised: free although the base cover pokes below z = 0
    down = np.array([0.0, 0, 0, np.pi / 2, np.pi / 2 - 0.05])  # bar pan away from base, pitched down into floor
    for chk in (fast, exact):
        assert chk.state_valid(up)
        assert not chk.state_valid(down)
    # leaving the workspace sideways is invalid for the base too
    out = np.array([2.9, 0, 0, 0, -0.3])
    assert not fast.state_valid(out) and not exact.state_valid(out)


def test_self_collision_pair_detected():
    robot, scene = ToyRobot(), toy_scene(lo=(-3, -3, -1))  # floor out of the way
    fast, exact = FastChecker(robot, scene, fk=toy_fk), ExactChecker(robot, scene, fk=toy_fk)
    q = np.array([0.0, 0, 0, 0, 1.2])  # bar pitched down through the base box
    assert not exact.state_valid(q) and not fast.state_valid(q)
    robot.self_collision_pairs = np.zeros((0, 2), int)
    assert FastChecker(robot, scene, fk=toy_fk).state_valid(q)
    assert ExactChecker(robot, scene, fk=toy_fk).state_valid(q)


def test_thin_board_between_free_states_is_caught():
    robot = ToyRobot()
    board = [[0.9, -1.0, 0.0], [0.92, 1.0, 1.5]]  # 2 cm thick wall across the base's way
    scene = toy_scene([board])
    fast, exact = FastChecker(robot, scene, fk=toy_fk), ExactChecker(robot, scene, fk=toy_fk)
    q0, q1 = np.array([0.0, 0, 0, 0, -0.3]), np.array([2.0, 0, 0, 0, -0.3])
    for chk in (fast, exact):
        assert chk.state_valid(q0) and chk.state_valid(q1)
        assert not chk.edge_valid(q0, q1)
    # the swinging bar (1 cm per step at the tip... 0.6 m lever) must not tunnel through a board either
    scene2 = toy_scene([[[0.3, 0.0, 0.0], [0.5, 0.02, 1.0]]])
    fast2, exact2 = FastChecker(robot, scene2, fk=toy_fk), ExactChecker(robot, scene2, fk=toy_fk)
    a, b = np.array([0.0, 0, 0, -0.6, 0]), np.array([0.0, 0, 0, 0.6, 0])
    assert fast2.state_valid(a) and fast2.state_valid(b)
    assert not fast2.edge_valid(a, b) and not exact2.edge_valid(a, b)
    assert fast2.edges_valid(np.stack([a, a]), np.stack([b, a])).tolist() == [False, True]


def test_edge_discretisation():
    robot = ToyRobot()
    q0 = np.zeros(5)
    q1 = np.array([0.03, 0.04, 0.0, 0.021, -0.01])  # base moves 0.05 m: 5 steps of 0.01
    assert edge_steps(robot, q0[None], q1[None], 0.01)[0] == 5
    q1 = np.array([0.0, 0.0, 0.0, 0.0, -0.1])
    assert edge_steps(robot, q0[None], q1[None], 0.01)[0] == 10
    for n in (1, 2, 3, 7, 16, 33):
        order = bisection_order(n)
        assert sorted(order.tolist()) == list(range(n + 1))
        assert order[0] == n and order[1] == 0
    assert bisection_order(8).tolist() == [8, 0, 4, 2, 6, 1, 3, 5, 7]
    fast = FastChecker(robot, toy_scene(), fk=toy_fk)
    states = fast.edge_states(q0, q1)
    assert len(states) == 11
    assert np.max(np.abs(np.diff(np.sort(states[:, 4])))) <= 0.01 + 1e-12


def test_bad_input_raises():
    robot = ToyRobot()
    fast = FastChecker(robot, toy_scene(), fk=toy_fk)
    with pytest.raises(ValueError, match="expected shape"):
        fast.state_valid(np.zeros(4))
    with pytest.raises(ValueError, match="non-finite"):
        fast.states_valid(np.full((2, 5), np.nan))
    with pytest.raises(ValueError, match="max_step"):
        fast.edge_valid(np.zeros(5), np.ones(5), max_step=0.0)
    with pytest.raises(ValueError, match="margin"):
        FastChecker(robot, toy_scene(), margin=-1.0, fk=toy_fk)


def test_bench_reports_every_number():
    from vistamp_ros.collision.bench import kernel_timings

    rng = np.random.default_rng(8)
    out = kernel_timings(ToyRobot(), _cluttered_scene(rng), n_states=400, n_edges=10, fk=toy_fk)
    for key in ("fast_us_single", "fast_us_batch", "exact_us_batch", "false_positive_rate", "fast_us_edge",
                "exact_us_edge", "fast_states_per_edge"):
        assert np.isfinite(out[key]) and out[key] >= 0, key
    assert out["misses"] == 0
