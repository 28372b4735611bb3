"""Certified-free self-pair tables: every configuration in a cell marked free is free for the real meshes."""

import coal
import numpy as np
import pytest

from vistamp_ros.collision.pair_tables import TWO_PI, _rho, build_pair_table, pair_joints
from vistamp_ros.robot.kinematics import link_poses_batch
from vistamp_ros.robot.model import load_robot


@pytest.fixture(scope="module")
def robot():
    return load_robot("ur5_mobile")


def _bvh(mesh):
    m = coal.BVHModelOBBRSS()
    m.beginModel(len(mesh[1]), len(mesh[0]))
    m.addVertices(np.ascontiguousarray(mesh[0], dtype=np.float64))
    m.addTriangles(np.ascontiguousarray(mesh[1], dtype=np.int64))
    m.endModel()
    return m


def _pair(robot, a_name, b_name):
    return robot.link_names.index(a_name), robot.link_names.index(b_name)


def test_forearm_wrist2_table_is_sound_and_useful(robot):
    a, b = _pair(robot, "forearm_link", "wrist_2_link")
    joints = pair_joints(robot, a, b)
    assert [robot.chain_joint_names[j] for j in joints] == ["wrist_1_joint", "wrist_2_joint"]
    table = build_pair_table(robot, link_poses_batch, a, b)
    n = table.shape[0]
    rng = np.random.default_rng(0)
    Q = rng.uniform(robot.lower, robot.upper, (20000, robot.dof))  # every joint random: only two may matter
    qi = [int(robot.chain_qidx[j]) for j in joints]
    cell = np.minimum((np.mod(Q[:, qi], TWO_PI) * n / TWO_PI).astype(int), n - 1)
    free = table[cell[:, 0], cell[:, 1]] == 0
    P = link_poses_batch(robot, Q)
    ga, gb = _bvh(robot.link_meshes[a]), _bvh(robot.link_meshes[b])
    req, res = coal.CollisionRequest(), coal.CollisionResult()
    hit = np.zeros(len(Q), dtype=bool)
    for i in range(len(Q)):
        res.clear()
        hit[i] = coal.collide(ga, coal.Transform3s(P[i, a, :3, :3], P[i, a, :3, 3]),
                              gb, coal.Transform3s(P[i, b, :3, :3], P[i, b, :3, 3]), req, res) > 0
    assert hit.any(), "the pair does collide somewhere"
    assert not np.any(free & hit), "a cell certified free holds a colliding configuration"
    assert free.mean() > 0.8  # covers overlap in ~3/4 of states; the table frees most of them


def test_rho_bounds_the_motion_of_the_far_link(robot):
    a, b = _pair(robot, "upper_arm_link", "wrist_1_link")
    joints = pair_joints(robot, a, b)
    rho = _rho(robot, link_poses_batch, a, b, joints)
    rng = np.random.default_rng(1)
    v = np.asarray(robot.link_meshes[b][0])
    for k, j in enumerate(joints):
        Q0 = rng.uniform(robot.lower, robot.upper, (200, robot.dof))
        Q1 = Q0.copy()
        d = rng.uniform(-0.3, 0.3, 200)
        Q1[:, robot.chain_qidx[j]] += d
        P0, P1 = link_poses_batch(robot, Q0), link_poses_batch(robot, Q1)
        for i in range(200):  # displacement of b's vertices in a's frame
            r0 = np.linalg.inv(P0[i, a]) @ P0[i, b]
            r1 = np.linalg.inv(P1[i, a]) @ P1[i, b]
            disp = np.linalg.norm(v @ (r1[:3, :3] - r0[:3, :3]).T + (r1[:3, 3] - r0[:3, 3]), axis=1).max()
            assert disp <= abs(d[i]) * rho[k] + 1e-9


def test_pairs_through_a_prismatic_joint_do_not_qualify(robot):
    # base_x/base_y never lie between two collision links of the arm, so every listed pair qualifies or has > 3
    # joints; a fake chain with a prismatic joint between the links must be refused
    class Fake:
        link_frame = np.array([0, 2])
        chain_type = np.array([2, 1])
        chain_qidx = np.array([0, 1])
        chain_origin = np.zeros((2, 4, 4))
        chain_axis = np.zeros((2, 3))

    assert pair_joints(Fake(), 0, 1) is None
