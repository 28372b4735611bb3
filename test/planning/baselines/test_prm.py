"""The PRM baseline (prm.py): goals only from the FOVs of its uniform batches; its declared extensions."""

from __future__ import annotations

import time

import numpy as np

from vistamp_ros.geometry.primitives import Sphere
from vistamp_ros.planning.baselines.prm import PRMOptions, plan_prm
from vistamp_ros.planning.roadmap import Roadmap
from vistamp_ros.planning.status import Status

from ..conftest import make_query


def test_prm_declares_what_it_uses_of_the_extensions():
    o = PRMOptions().roadmap
    assert o.check_batch_fovs and o.stow_slice is not None and o.retraction is not None
    assert o.reachable_bases is None and o.direct_connect is None  # they act on sampled goals: PRM has none


def test_prm_finds_a_goal_among_its_batches_and_keeps_the_roadmap(tiny_world):
    start = next(iter(tiny_world.scene.start_states.values())).q
    apex, axis = tiny_world.beams(start[None])
    side = np.cross(axis[0], [0.0, 0.0, 1.0])
    target = Sphere(apex[0] + 1.2 * axis[0] + 0.5 * side / np.linalg.norm(side), 0.08)
    roadmap = Roadmap(tiny_world.robot.dof, tiny_world.robot.joint_weights)
    query = make_query(tiny_world, start=start, target=target, seed=3, deadline=time.perf_counter() + 30)
    outcome = plan_prm(query, roadmap)
    assert outcome.status == Status.SUCCESS, outcome.message
    assert query.sees(outcome.path[-1])
    assert all(query.edge_valid(a, b) for a, b in zip(outcome.path[:-1], outcome.path[1:]))
    n = roadmap.n_nodes
    second = plan_prm(make_query(tiny_world, start=start, target=target, seed=4, deadline=time.perf_counter() + 30),
                      roadmap)
    assert second.status == Status.SUCCESS and second.stats["iterations"] == 0  # answered by the stored FOVs
    assert roadmap.n_nodes == n + 1  # only the new start
