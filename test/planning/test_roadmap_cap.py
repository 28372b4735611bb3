"""The roadmap growth policy (roadmap_cap.py): within the cap nothing changes; above it the least useful nodes go."""

from __future__ import annotations

import numpy as np

from vistamp_ros.planning.roadmap import Roadmap
from vistamp_ros.planning.roadmap_cap import RoadmapCap, enforce_cap, keep_most_useful, roadmap_megabytes


def _components(sizes, dof=3):
    """A roadmap of chains of the given sizes (a chain of k nodes: k-1 edges), every node with a stored beam."""
    rm = Roadmap(dof)
    rng = np.random.default_rng(0)
    for k in sizes:
        ids = rm.add_nodes(rng.uniform(-1, 1, (k, dof)), apex=rng.uniform(size=(k, 3)), axis=rng.uniform(size=(k, 3)))
        for a, b in zip(ids[:-1], ids[1:]):
            rm.add_edge(a, b)
    return rm


def test_within_the_cap_the_roadmap_is_left_as_it_is():
    rm = _components([5, 3])
    same, text = enforce_cap(rm, RoadmapCap(max_nodes=8, max_mb=1.0))
    assert same is rm and text is None


def test_over_the_node_cap_small_components_go_first_and_what_stays_is_intact():
    rm = _components([2, 10, 1, 6])  # nodes 0-1, 2-11, 12, 13-18
    rm.block_edge(3, 4)
    pruned, text = enforce_cap(rm, RoadmapCap(max_nodes=16, max_mb=1.0, prune_to=1.0))
    assert "pruned to 16 nodes" in text
    kept = np.r_[2:12, 13:19]  # the 10- and the 6-node chains
    np.testing.assert_array_equal(pruned.nodes, rm.nodes[kept])
    np.testing.assert_array_equal(pruned.apex, rm.apex[kept])
    np.testing.assert_array_equal(pruned.axis, rm.axis[kept])
    assert pruned.n_edges == 9 + 5 - 1  # the blocked edge is not carried over
    labels = pruned.component_labels()
    assert len(np.unique(labels)) == 3  # the 10-chain split where its blocked edge was: 2 + 8, and the 6-chain
    assert pruned.shortest_path(10, [15]) is not None and pruned.shortest_path(0, [9]) is None


def test_a_single_component_is_thinned_from_its_least_connected_nodes():
    rm = _components([6])  # a chain: the two ends have degree 1
    keep = keep_most_useful(rm, 4)
    np.testing.assert_array_equal(np.flatnonzero(keep), [1, 2, 3, 4])


def test_the_size_cap_binds_too_and_prunes_below_it():
    rm = _components([400, 300, 50], dof=9)
    cap = RoadmapCap(max_nodes=10_000, max_mb=0.8 * roadmap_megabytes(rm), prune_to=0.9)
    pruned, text = enforce_cap(rm, cap)
    assert text is not None and roadmap_megabytes(pruned) <= 0.9 * cap.max_mb + 1e-9
    assert enforce_cap(pruned, cap)[1] is None  # hysteresis: the next check finds it under the cap


def test_validity_and_edge_versions_survive_a_prune():
    rm = _components([4, 4])
    node_ok = np.ones(8, dtype=bool)
    node_ok[1] = False  # an obstacle on node 1 splits the first chain
    rm.revalidate(node_ok, "v2")
    rm.mark_verified(2, 3)
    pruned = rm.subgraph(np.ones(8, dtype=bool))
    np.testing.assert_array_equal(pruned.node_ok, node_ok)
    assert pruned.scene_version == "v2" and pruned.world_version == rm.world_version
    assert pruned.unverified_edges([2, 3]) == [] and pruned.unverified_edges([4, 5]) == [(4, 5)]
    assert not pruned.connected(0, 2) and pruned.connected(2, 3)


def test_the_session_holds_each_roadmap_to_its_cap():
    from vistamp_ros.geometry.primitives import Sphere
    from vistamp_ros.planning.session import PlanningSession, SessionOptions
    from vistamp_ros.planning.status import Status
    from vistamp_ros.robot.kinematics import flashlight_ray
    from vistamp_ros.robot.model import load_robot
    from vistamp_ros.scene.loader import load_scene

    scene = load_scene("tiny")
    session = PlanningSession(load_robot(scene.default_robot), scene,
                              options=SessionOptions(roadmap_cap=RoadmapCap(max_nodes=12, prune_to=0.5)))
    start = next(iter(scene.start_states.values())).q
    apex, axis = flashlight_ray(session.robot, start)
    side = np.cross(axis, [0.0, 0.0, 1.0]) / np.linalg.norm(np.cross(axis, [0.0, 0.0, 1.0]))
    for i in range(3):  # targets beside the start beam, not yet seen (as test_session's)
        target = Sphere(apex + (1.0 + 0.3 * i) * axis + (0.8 - 0.4 * i) * side, 0.08)
        result = session.plan(start, target, "fov_prm", 0.75, time_limit=30.0, seed=i)
        assert result.status == Status.SUCCESS, result.message
        assert session.roadmap("fov_prm").n_nodes <= 12
    assert any(e.startswith("fov_prm roadmap over its cap") for e in session.events), session.events
