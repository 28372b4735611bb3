"""k-nearest connection (roadmap_connect.py): only checked edges, one per component once connected, the deadline."""

from __future__ import annotations

import time

import numpy as np

from vistamp_ros.planning.roadmap import Roadmap
from vistamp_ros.planning.roadmap_connect import ConnectOptions, add_states, connect_nodes, node_at

from .conftest import make_query, valid_states


def test_every_edge_is_checked_short_and_stored_with_its_fov(cell_world):
    query = make_query(cell_world)
    roadmap = Roadmap(cell_world.robot.dof, cell_world.robot.joint_weights)
    ids = add_states(query, roadmap, valid_states(cell_world, np.random.default_rng(1), 60))
    apex, axis = cell_world.beams(roadmap.nodes)
    np.testing.assert_allclose(roadmap.apex, apex)
    np.testing.assert_allclose(roadmap.axis, axis)
    options = ConnectOptions(k_nearest=5, max_edge_length=2.0)
    added = connect_nodes(query, roadmap, ids, options)
    u, v, w = roadmap.edges
    assert added == len(u) > 0 and query.counters.edge_checks >= added
    assert np.all(w <= 2.0)
    assert all(cell_world.fast.edge_valid(roadmap.nodes[a], roadmap.nodes[b], cell_world.edge_resolution) for a, b in zip(u, v))


def test_node_at_reuses_an_existing_node(cell_world):
    query = make_query(cell_world)
    roadmap = Roadmap(cell_world.robot.dof, cell_world.robot.joint_weights)
    q = valid_states(cell_world, np.random.default_rng(2), 1)[0]
    i = node_at(query, roadmap, q, ConnectOptions())
    assert node_at(query, roadmap, q.copy(), ConnectOptions()) == i and roadmap.n_nodes == 1


def test_connection_stops_at_the_deadline(cell_world):
    late = make_query(cell_world, deadline=time.perf_counter() - 1.0)
    roadmap = Roadmap(cell_world.robot.dof, cell_world.robot.joint_weights)
    ids = add_states(late, roadmap, valid_states(cell_world, np.random.default_rng(3), 30))
    connect_nodes(late, roadmap, ids, ConnectOptions())
    on_time = make_query(cell_world)
    connect_nodes(on_time, roadmap, ids, ConnectOptions())
    assert late.counters.edge_checks < on_time.counters.edge_checks  # only the first node's edges
