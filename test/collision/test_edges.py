"""Single edges on both tiers: the fused fast kernel (FK inside, bisection order) against the batched path, and the
exact tier's whole-path check against per-edge checks, on the real robots and scenes."""

import numpy as np
import pytest

from vistamp_ros.collision.common import edge_steps, edge_steps_one, interpolate
from vistamp_ros.collision.exact import ExactChecker
from vistamp_ros.collision.fast import FastChecker
from vistamp_ros.robot.kinematics import link_poses_batch
from vistamp_ros.robot.model import load_robot
from vistamp_ros.scene.loader import load_scene


@pytest.fixture(scope="module", params=[("ur5_mobile", "double_room"), ("ur5_fixed", "ur5_cell")], ids=["mobile", "fixed"])
def world(request):
    robot, scene = load_robot(request.param[0]), load_scene(request.param[1])
    return robot, scene, ExactChecker(robot, scene)


def _free_states(robot, exact, rng, n=3000):
    Q = rng.uniform(robot.lower, robot.upper, (n, robot.dof))
    if robot.n_base:
        Q[:, :2] = rng.uniform(-2.25, 2.25, (n, 2))  # in the rooms, among the furniture
    return Q[exact.states_valid(Q)]


def _edges(robot, free, rng, n):
    """Edges from free states by steps of mixed size; a third move the base only, a third the arm only."""
    A = free[rng.integers(len(free), size=n)]
    B = np.clip(A + rng.normal(0.0, 0.3, A.shape) * rng.choice([0.2, 1.0, 3.0], size=(n, 1)), robot.lower,
                robot.upper)
    nb = robot.n_base
    if nb:
        B[: n // 3, nb:] = A[: n // 3, nb:]
        B[n // 3: 2 * n // 3, :nb] = A[n // 3: 2 * n // 3, :nb]
    return A, B


def test_fused_fast_edge_equals_the_batched_kernel(world):
    robot, scene, exact = world
    rng = np.random.default_rng(11)
    fused = FastChecker(robot, scene)
    batched = FastChecker(robot, scene, fk=link_poses_batch)  # a given FK: states built in numpy, one FK batch
    A, B = _edges(robot, _free_states(robot, exact, rng), rng, 400)
    got = np.array([fused.edge_valid(a, b) for a, b in zip(A, B)])
    want = np.array([batched.edge_valid(a, b) for a, b in zip(A, B)])
    np.testing.assert_array_equal(got, want)
    assert 0.1 < got.mean() < 0.95, "the sample should hold both free and colliding edges"
    assert fused.n_state_checks == batched.n_state_checks  # same states, same order, same early exit


def test_scalar_step_count_equals_the_batched_one(world):
    robot, _scene, _exact = world
    rng = np.random.default_rng(14)
    A = rng.uniform(robot.lower, robot.upper, (500, robot.dof))
    B = A + rng.normal(0.0, 1.0, A.shape) * rng.choice([1e-4, 0.05, 1.0], size=(500, 1))
    B[:50] = A[:50]  # zero-length edges: one segment
    for step in (0.01, 0.005, 0.3):
        want = edge_steps(robot, A, B, step)
        assert [edge_steps_one(robot, a, b, step) for a, b in zip(A, B)] == want.tolist()
    with pytest.raises(ValueError, match="max_step"):
        edge_steps_one(robot, A[0], B[0], 0.0)


def test_single_state_input_is_checked(world):
    robot, scene, _exact = world
    fast = FastChecker(robot, scene)
    q = 0.5 * (robot.lower + robot.upper)
    assert fast.state_valid(q.tolist()) == fast.state_valid(q) == fast.states_valid(q[None])[0]
    with pytest.raises(ValueError, match="non-finite"):
        fast.state_valid(np.full(robot.dof, np.nan))
    with pytest.raises(ValueError, match="expected"):
        fast.state_valid(np.zeros(robot.dof + 1))
    with pytest.raises(ValueError, match="non-finite"):
        fast.edge_valid(q, np.full(robot.dof, np.inf))


def test_fused_fast_edge_is_conservative_against_the_meshes(world):
    robot, scene, exact = world
    rng = np.random.default_rng(12)
    fast = FastChecker(robot, scene)
    A, B = _edges(robot, _free_states(robot, exact, rng), rng, 200)
    for a, b in zip(A, B):
        if fast.edge_valid(a, b, 0.005):
            assert exact.edge_valid(a, b, 0.005)


def _dense_first_invalid(robot, exact, path, step=0.005):
    for k, (a, b) in enumerate(zip(path[:-1], path[1:])):
        n = int(edge_steps(robot, a[None], b[None], step)[0])
        if not exact.states_valid(interpolate(a, b, np.arange(n + 1), n)).all():
            return k
    return -1


def test_exact_whole_path_check_finds_the_first_colliding_segment(world):
    robot, scene, exact = world
    rng = np.random.default_rng(13)
    free = _free_states(robot, exact, rng)
    results = []
    for trial in range(90):
        K = int(rng.integers(2, 6))
        path = np.clip(free[rng.integers(len(free))] + rng.normal(0.0, 0.25, (K, robot.dof)), robot.lower,
                       robot.upper)
        path[0] = free[rng.integers(len(free))]
        nb = robot.n_base
        if nb and trial % 3 == 0:  # base-only segments: every arm pair keeps its relative pose
            path[1:, nb:] = path[0, nb:]
        if trial % 3 == 1:  # wrists still: the forearm - wrist pairs are rigid
            path[1:, -3:] = path[0, -3:]
        got = exact.first_invalid_segment(path, 0.005, batch=64)
        assert got == _dense_first_invalid(robot, exact, path), f"trial {trial}"
        results.append(got)
    results = np.array(results)
    assert np.any(results == -1) and np.any(results > 0), "need valid paths and late collisions"


def test_exact_whole_path_check_on_degenerate_paths(world):
    robot, scene, exact = world
    free = _free_states(robot, exact, np.random.default_rng(14))
    assert exact.first_invalid_segment(free[:1]) == -1
    assert exact.first_invalid_segment(np.repeat(free[:1], 3, axis=0)) == -1  # zero-length segments
    with pytest.raises(ValueError):
        exact.first_invalid_segment(np.zeros((3, robot.dof + 1)))
