"""The VIR baseline (vir.py, vir_clusters.py): clusters from the injected seed, goals lifted from linked clusters."""

from __future__ import annotations

import time

import numpy as np
import pytest

from vistamp_ros.geometry.primitives import Sphere
from vistamp_ros.planning.baselines.vir import VIRPlannerOptions, plan_vir
from vistamp_ros.planning.baselines.vir_clusters import VIROptions, build_vir_clusters
from vistamp_ros.planning.roadmap import Roadmap
from vistamp_ros.planning.status import Status

from ..conftest import make_query

SMALL = VIROptions(n_samples=1500, n_reference=200)


@pytest.fixture(scope="module")
def clusters(tiny_world):
    return build_vir_clusters(tiny_world.scene, tiny_world.occluder, SMALL, np.random.default_rng(SMALL.seed))


def test_vir_plans_to_a_seeing_state(tiny_world, clusters):
    start = next(iter(tiny_world.scene.start_states.values())).q
    apex, axis = tiny_world.beams(start[None])
    target = Sphere(apex[0] + 1.2 * axis[0], 0.08)
    query = make_query(tiny_world, start=start, target=target, seed=5, deadline=time.perf_counter() + 30)
    outcome = plan_vir(query, Roadmap(tiny_world.robot.dof, tiny_world.robot.joint_weights), clusters,
                       VIRPlannerOptions(clusters=SMALL))
    assert outcome.status == Status.SUCCESS, outcome.message
    assert query.sees(outcome.path[-1])
    assert all(query.edge_valid(a, b) for a, b in zip(outcome.path[:-1], outcome.path[1:]))
