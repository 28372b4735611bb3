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


def test_clusters_round_trip_through_their_cache_and_a_damaged_file_is_refused(tiny_world, clusters, tmp_path):
    from vistamp_ros.planning.baselines.vir_clusters import load_vir_clusters, save_vir_clusters, vir_clusters_key
    from vistamp_ros.planning.cache_io import CorruptCacheError, StaleCacheError

    key = vir_clusters_key(tiny_world.scene, SMALL)
    assert key != vir_clusters_key(tiny_world.scene, VIROptions(n_samples=1500, n_reference=200, seed=1))
    save_vir_clusters(clusters, tmp_path / "vir_clusters.npz", key)
    back = load_vir_clusters(tmp_path / "vir_clusters.npz", key)
    np.testing.assert_array_equal(back.points, clusters.points)
    np.testing.assert_array_equal(back.labels, clusters.labels)
    np.testing.assert_array_equal(back.links, clusters.links)
    with pytest.raises(StaleCacheError):
        load_vir_clusters(tmp_path / "vir_clusters.npz", "another key")
    with np.load(tmp_path / "vir_clusters.npz") as data:
        arrays = dict(data)
    arrays["labels"] = arrays["labels"] + clusters.n_clusters  # labels past the last cluster
    np.savez(tmp_path / "bad.npz", **arrays)
    with pytest.raises(CorruptCacheError, match="inconsistent"):
        load_vir_clusters(tmp_path / "bad.npz", key)


def test_a_session_builds_the_clusters_once_per_scene_and_keeps_them_across_object_changes(tmp_path):
    from vistamp_ros.planning.session import PlanningSession, SessionOptions
    from vistamp_ros.robot.model import load_robot
    from vistamp_ros.scene.loader import load_scene
    from vistamp_ros.scene.objects import box_object

    scene = load_scene("tiny")
    robot = load_robot(scene.default_robot)
    options = SessionOptions(vir=VIRPlannerOptions(clusters=SMALL))
    first = PlanningSession(robot, scene, cache_dir=tmp_path, options=options)
    built = first.vir_clusters()
    first.set_objects({"box": box_object("box", [0.1, 0.1, 0.1], [0.5, 0.5, 0.5])})
    assert first.vir_clusters() is built
    assert "vir_clusters.npz" in {p.name for p in first.save()}
    again = PlanningSession(robot, scene, cache_dir=tmp_path, options=options)
    np.testing.assert_array_equal(again.vir_clusters().links, built.links)
    assert any(e.startswith("loaded VIR clusters") for e in again.events), again.events
    assert not any(e.startswith("built VIR clusters") for e in again.events)
