"""Fast vs exact tier on the real robots and scenes: the fast tier must never call free what the meshes hit."""

import numpy as np
import pytest

from vistamp_ros.collision.exact import ExactChecker
from vistamp_ros.collision.fast import FastChecker
from vistamp_ros.robot.model import load_robot
from vistamp_ros.scene.loader import load_scene
from vistamp_ros.scene.model import Scene

ROOMS = (np.array([-2.25, -2.25]), np.array([2.25, 2.25]))  # double_room: both rooms, x, y in [-2.25, 2.25]


@pytest.fixture(scope="module")
def mobile():
    robot, scene = load_robot("ur5_mobile"), load_scene("double_room")
    return robot, scene, FastChecker(robot, scene), ExactChecker(robot, scene)


@pytest.fixture(scope="module")
def fixed():
    robot, scene = load_robot("ur5_fixed"), load_scene("ur5_cell")
    return robot, scene, FastChecker(robot, scene), ExactChecker(robot, scene)


def _empty(lo=(-20.0, -20.0, -20.0), hi=(20.0, 20.0, 20.0)):
    return Scene(name="empty", workspace_lo=np.array(lo), workspace_hi=np.array(hi))


def _mobile_states(robot, n, rng):
    """1/3 base anywhere in the workspace, 1/3 in the rooms, 1/3 in the rooms with the upper arm raised (shoulder
    lift in [-pi, 0]) so that the arm meets walls, shelves and bins rather than the floor."""
    Q = rng.uniform(robot.lower, robot.upper, (n, robot.dof))
    Q[:, :2] = rng.uniform(-5.0, 5.0, (n, 2))
    k = n // 3
    Q[k:, :2] = rng.uniform(*ROOMS, (n - k, 2))
    Q[2 * k:, 4] = rng.uniform(-np.pi, 0.0, n - 2 * k)
    return Q


def _report(name, f, e):
    misses = int(np.sum(f & ~e))
    fp = float(np.sum(~f & e) / max(np.sum(e), 1))
    print(f"\n{name}: {len(f)} states, exact free {e.mean():.3f}, fast free {f.mean():.3f}, "
          f"misses {misses}, false-positive rate {fp:.3f}")
    return misses, fp


def test_mobile_double_room_no_misses(mobile):
    robot, scene, fast, exact = mobile
    rng = np.random.default_rng(2024)
    Q = _mobile_states(robot, 21000, rng)
    f, e = fast.states_valid(Q), exact.states_valid(Q)
    misses, fp = _report("ur5_mobile/double_room", f, e)
    assert misses == 0, f"fast tier called {misses} colliding states free, e.g. {Q[f & ~e][:3].tolist()}"
    # the sample must exercise the scene: states the fast tier (conservative) calls free without obstacles but
    # the exact tier rejects in the room are scene contacts
    f_empty = FastChecker(robot, _empty(scene.workspace_lo + [0, 0, 0], scene.workspace_hi)).states_valid(Q)
    scene_hits = int(np.sum(f_empty & ~e))
    assert scene_hits > 1500, scene_hits
    assert 0.1 < e.mean() < 0.9
    assert fp < 0.5  # loose sanity bound on the cover's tightness; the measured rate is printed above


def test_fixed_cell_no_misses(fixed):
    robot, scene, fast, exact = fixed
    rng = np.random.default_rng(7)
    Q = rng.uniform(robot.lower, robot.upper, (10000, robot.dof))
    Q[5000:, 1] = rng.uniform(-np.pi, 0.0, 5000)  # half with the upper arm raised towards table and shelf
    f, e = fast.states_valid(Q), exact.states_valid(Q)
    misses, fp = _report("ur5_fixed/ur5_cell", f, e)
    assert misses == 0, f"fast tier called {misses} colliding states free, e.g. {Q[f & ~e][:3].tolist()}"
    assert 0.1 < e.mean() < 0.9
    assert fp < 0.5


def test_no_misses_at_the_contact_boundary(mobile):
    """Bisect segments between an exact-free and an exact-colliding state down to 1e-4 rad: the colliding end is
    within ~0.1 mm of first contact, where an under-sized cover or a rounding bug would show."""
    robot, scene, fast, exact = mobile
    rng = np.random.default_rng(11)
    Q = _mobile_states(robot, 3000, rng)
    e = exact.states_valid(Q)
    free, hit = Q[e][:150], Q[~e][:150]
    a, b = free.copy(), hit.copy()
    for _ in range(14):
        m = 0.5 * (a + b)
        ok = exact.states_valid(m)
        a[ok], b[~ok] = m[ok], m[~ok]
    assert np.all(np.max(np.abs(b - a), axis=1) < 2e-3 * np.max(np.abs(hit - free), axis=1) + 1e-12)
    assert not np.any(exact.states_valid(b))
    assert not np.any(fast.states_valid(b)), "fast tier free at a state the meshes touch"


def test_single_and_batched_calls_agree(mobile):
    robot, scene, fast, exact = mobile
    rng = np.random.default_rng(3)
    Q = _mobile_states(robot, 300, rng)
    batch = fast.states_valid(Q)
    np.testing.assert_array_equal([fast.state_valid(q) for q in Q], batch)
    par = FastChecker(robot, scene, parallel_threshold=1)
    np.testing.assert_array_equal(par.states_valid(Q), batch)
    a, b = Q[:40], np.clip(Q[:40] + 0.2, robot.lower, robot.upper)
    np.testing.assert_array_equal(par.edges_valid(a, b), fast.edges_valid(a, b))
    np.testing.assert_array_equal([exact.state_valid(q) for q in Q[:60]], exact.states_valid(Q[:60]))


def test_self_collision_of_a_folded_arm(mobile):
    """Search folded arms (elbow near +-pi) with the exact checker in an empty world: every self-colliding one is
    rejected by the fast tier, and it is the self pairs that do it."""
    robot = mobile[0]
    world = _empty()
    fast, exact = FastChecker(robot, world), ExactChecker(robot, world)
    rng = np.random.default_rng(5)
    Q = rng.uniform(robot.lower, robot.upper, (3000, robot.dof))
    Q[:, 5] = rng.choice([-1, 1], 3000) * rng.uniform(2.4, np.pi, 3000)
    e = exact.states_valid(Q)
    folded = Q[~e]
    assert len(folded) > 20, "no self-colliding folded arm found"
    assert not np.any(fast.states_valid(folded))
    q = folded[0]
    assert not exact.state_valid(q) and not fast.state_valid(q)
    assert exact.min_distance(q) <= 0.0
    blind = FastChecker(robot, world, self_collision=False)
    assert blind.state_valid(q), "the folded state should be rejected by a self pair, not by bounds"


def test_thin_board_crossed_by_an_edge(fixed):
    """A 2 cm board at the flashlight's mid-edge position, between two free states of a 0.5 rad shoulder swing:
    the default resolution finds it, checking only the end states does not."""
    robot = fixed[0]
    rng = np.random.default_rng(9)
    ws = (np.array([-2.0, -2.0, -0.05]), np.array([2.0, 2.0, 2.5]))
    probe = FastChecker(robot, Scene(name="probe", workspace_lo=ws[0], workspace_hi=ws[1]))
    from vistamp_ros.robot.kinematics import flashlight_ray

    for _ in range(200):
        q0 = rng.uniform(robot.lower, robot.upper)
        q1 = q0.copy()
        q1[1] += 0.5
        if not (probe.state_valid(q0) and probe.state_valid(q1) and probe.edge_valid(q0, q1)):
            continue
        apex, _ = flashlight_ray(robot, 0.5 * (q0 + q1))
        board = np.array([[apex - [0.06, 0.06, 0.01], apex + [0.06, 0.06, 0.01]]])
        scene = Scene(name="board", workspace_lo=ws[0], workspace_hi=ws[1], boxes=board)
        fast, exact = FastChecker(robot, scene), ExactChecker(robot, scene)
        if not (exact.state_valid(q0) and exact.state_valid(q1) and fast.state_valid(q0) and fast.state_valid(q1)):
            continue
        assert not exact.edge_valid(q0, q1)
        assert not fast.edge_valid(q0, q1)
        assert fast.edge_valid(q0, q1, max_step=1.0), "end states alone should miss the board"
        return
    pytest.fail("no suitable board configuration found")


def test_edges_batch_matches_single_and_exact(mobile):
    robot, scene, fast, exact = mobile
    rng = np.random.default_rng(13)
    Q = _mobile_states(robot, 2000, rng)
    free = Q[fast.states_valid(Q)]
    a = free[:60]
    b = np.clip(a + rng.normal(scale=0.15, size=a.shape), robot.lower, robot.upper)
    batch = fast.edges_valid(a, b)
    np.testing.assert_array_equal(batch, [fast.edge_valid(p, q) for p, q in zip(a, b)])
    ex = exact.edges_valid(a, b)
    assert not np.any(batch & ~ex), "fast edge free where the exact edge collides"
    assert 0 < batch.sum() < len(batch)


def test_exact_edge_checks_every_state(mobile):
    robot, scene, fast, exact = mobile
    q0 = np.array([-3.5, -3.5, 0.0, 0.0, -1.5708, 0.0, -1.5708, 0.0, 0.0])  # corridor, arm up
    q1 = q0.copy()
    q1[0] += 0.05  # 0.05 m at 0.005: 10 segments, 11 states
    assert exact.state_valid(q0)
    n0 = exact.n_state_checks
    assert exact.edge_valid(q0, q1)
    assert exact.n_state_checks - n0 == 11
    assert exact.min_distance(q0) > 0.0
    assert exact.min_distance(q0, include_self=False) > 0.5  # corridor: > 0.5 m from walls
    q2 = q0.copy()
    q2[0] = -4.95 + 0.25  # base box (half width 0.3) pushed 5 cm into the perimeter wall
    assert exact.min_distance(q2, include_self=False) <= 0.0 and not exact.state_valid(q2)
