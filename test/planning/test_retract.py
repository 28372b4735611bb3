"""Retraction chains, the arm-only RRT-Connect and the winding offset, on the real UR5 in double_room."""

from __future__ import annotations

import time

import numpy as np
import pytest

from vistamp_ros.planning.retract import arm_connect, first_free_chain, retraction_chains
from vistamp_ros.robot.model import load_robot

from .conftest import make_query

TAU = 2.0 * np.pi


def random_valid(mobile_world, rng, n):
    """Valid states of the mobile UR5 with arms away from the stow pose."""
    out = []
    while len(out) < n:
        Q = mobile_world.sample(rng, 64)
        Q[:, mobile_world.robot.n_base:] = rng.uniform(-np.pi, np.pi, (64, 6))
        out.extend(Q[mobile_world.fast.states_valid(Q)])
    return np.asarray(out[:n])


def test_chains_end_at_the_twin_and_keep_the_base(mobile_world):
    q = np.array([3.6, 0.0, 1.0, 0.5, -1.0, 1.0, -0.5, 0.3, 2.0])
    chains = retraction_chains(mobile_world, q)
    twin = mobile_world.retracted(q)
    assert len(chains) == 4
    np.testing.assert_array_equal(twin[:3], q[:3])
    np.testing.assert_array_equal(twin[3:], mobile_world.robot.stow_arm)
    for chain in chains:
        np.testing.assert_array_equal(chain[-1], twin)
        for v in chain:
            np.testing.assert_array_equal(v[:3], q[:3])
    # the staged chains move one joint group first: the via state has the group at the stow pose, the rest at q
    via = chains[1][0]
    np.testing.assert_array_equal(via[6:], mobile_world.robot.stow_arm[3:])
    np.testing.assert_array_equal(via[3:6], q[3:6])


def test_retractions_are_collision_free_and_deterministic(mobile_world):
    rng = np.random.default_rng(3)
    joined = 0
    for i, q in enumerate(random_valid(mobile_world, rng, 12)):
        query = make_query(mobile_world, start=q, seed=i)
        chain = first_free_chain(query, q)
        if chain is None:
            chain = arm_connect(query, q, mobile_world.retracted(q), max_nodes=300)
            again = arm_connect(make_query(mobile_world, start=q, seed=i), q, mobile_world.retracted(q), max_nodes=300)
            assert (chain is None) == (again is None)
            if chain is not None:
                np.testing.assert_array_equal(np.asarray(chain), np.asarray(again))
        if chain is None:
            continue
        joined += 1
        states = [q, *chain]
        np.testing.assert_array_equal(states[-1], mobile_world.retracted(q))
        assert all(query.valid(v) for v in states)
        assert all(query.edge_valid(a, b) for a, b in zip(states[:-1], states[1:]))
        assert all(np.array_equal(v[:3], q[:3]) for v in states)  # the base never moves
    assert joined >= 6  # most random arms fold in place (measured 54 of 60 after unwinding)


def test_arm_connect_stops_at_the_deadline(mobile_world):
    rng = np.random.default_rng(4)
    for q in random_valid(mobile_world, rng, 30):
        if first_free_chain(make_query(mobile_world, start=q), q) is None:
            late = make_query(mobile_world, start=q, deadline=time.perf_counter() - 1.0)
            assert arm_connect(late, q, mobile_world.retracted(q), max_nodes=300) is None
            assert late.counters.state_checks == 0
            return
    pytest.fail("every state folds straight: nothing to check")


def test_winding_offset_unwinds_the_shoulder_and_keeps_the_stow_copy_in_limits():
    robot = load_robot("ur5_mobile")
    q = np.array([1.0, 2.0, 0.5, 0.62, 5.77, -0.51, -2.37, 4.79, -0.65])
    off = robot.winding_offset(q)
    np.testing.assert_allclose(off[:4], 0.0)
    assert off[4] == pytest.approx(TAU)  # the shoulder lift's sheet: 5.77 is -0.51 one turn up
    assert off[7] == pytest.approx(TAU)  # wrist_2 4.79 is -1.49, nearer the stow pose's 0
    assert np.all(np.isclose(off / TAU, np.round(off / TAU)))
    assert robot.within_limits(q - off)
    stow = np.concatenate([q[:3], robot.stow_arm])
    assert robot.within_limits(stow + off)
    assert not np.any(robot.winding_offset(stow))
    # the fixed UR5 retracts to home (wrist_2 = -pi/2): unwinding wrist_2 = -5.0 to 1.28 would need home's copy
    # -pi/2 - 2 pi, outside the limits, so -5.0 keeps its winding
    fixed = load_robot("ur5_fixed")
    qf = np.array([0.0, -1.5708, 1.5708, -1.5708, -5.0, 0.0])
    assert fixed.winding_offset(qf)[4] == 0.0
