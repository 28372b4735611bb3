"""Roadmap: k-NN vs brute force, union-find vs scipy components, Dijkstra vs scipy.sparse.csgraph, persistence."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components, dijkstra

from vistamp_ros.planning.roadmap import Roadmap
from vistamp_ros.planning.cache_io import CorruptCacheError, StaleCacheError

W9 = np.array([9.0, 9.0, 9.0, 9.0, 8.0, 7.0, 6.0, 5.0, 4.0])  # the reference's weights (base 9, arm joint i 9-i)


def _random_roadmap(rng, n=600, dof=9, batches=7, **kw):
    rm = Roadmap(dof, W9[:dof], capacity=16, min_tail=32, **kw)
    for chunk in np.array_split(rng.uniform(-3, 3, size=(n, dof)), batches):
        rm.add_nodes(chunk)
    return rm


def test_knn_equals_brute_force():
    rng = np.random.default_rng(0)
    rm = _random_roadmap(rng, n=500)
    rm.nearest(np.zeros(9), 1)  # indexes the first 500 nodes
    rm.add_nodes(rng.uniform(-3, 3, size=(100, 9)))  # a tail below the rebuild threshold
    Q = rng.uniform(-3, 3, size=(50, 9))
    ids, d = rm.nearest(Q, 10)
    assert rm.n_kd_rebuilds >= 1 and rm._kd_n < rm.n_nodes  # both the tree and the tail were searched
    brute = np.linalg.norm((rm.nodes[None] - Q[:, None]) * W9, axis=2)
    order = np.argsort(brute, axis=1)[:, :10]
    assert np.array_equal(ids, order)
    assert np.allclose(d, np.take_along_axis(brute, order, 1), rtol=1e-12)
    i1, d1 = rm.nearest(Q[0], 3)
    assert i1.shape == (3,) and np.array_equal(i1, order[0, :3])
    # more neighbours than nodes: padded
    small = Roadmap(2, [1.0, 2.0])
    small.add_nodes([[0, 0], [1, 0]])
    ids, d = small.nearest([0.1, 0.0], 4)
    assert ids.tolist() == [0, 1, -1, -1] and np.isinf(d[2:]).all()
    assert d[1] == pytest.approx(0.9)


def test_knn_stays_correct_while_growing():
    rng = np.random.default_rng(1)
    rm = Roadmap(3, [1.0, 2.0, 0.5], capacity=4, min_tail=8)
    for _ in range(40):
        rm.add_nodes(rng.normal(size=(int(rng.integers(1, 30)), 3)))
        q = rng.normal(size=3)
        ids, _ = rm.nearest(q, 5)
        brute = np.argsort(np.linalg.norm((rm.nodes - q) * [1.0, 2.0, 0.5], axis=1))[:5]
        assert np.array_equal(ids[: min(5, rm.n_nodes)], brute)


def _random_edges(rm, rng, m):
    for _ in range(m):
        i, j = rng.integers(0, rm.n_nodes, 2)
        rm.add_edge(int(i), int(j))


def test_components_equal_scipy():
    rng = np.random.default_rng(2)
    rm = _random_roadmap(rng, n=400)
    _random_edges(rm, rng, 330)  # sparse: many components
    u, v, w = rm.edges
    graph = coo_matrix((np.ones(len(u)), (u, v)), shape=(rm.n_nodes, rm.n_nodes))
    n_comp, labels = connected_components(graph, directed=False)
    ours = rm.component_labels()
    assert len(np.unique(ours)) == n_comp > 1
    # same partition: the pair (ours, scipy) labels map one-to-one
    pairs = np.unique(np.stack([ours, labels]), axis=1)
    assert pairs.shape[1] == n_comp
    for _ in range(200):
        a, b = rng.integers(0, rm.n_nodes, 2)
        assert rm.connected(a, b) == (labels[a] == labels[b])


def test_dijkstra_equals_scipy():
    rng = np.random.default_rng(3)
    rm = _random_roadmap(rng, n=300)
    _random_edges(rm, rng, 700)
    u, v, w = rm.edges
    graph = coo_matrix((w, (u, v)), shape=(rm.n_nodes, rm.n_nodes)).tocsr()
    for start in rng.integers(0, rm.n_nodes, 5):
        ref = dijkstra(graph, directed=False, indices=int(start))
        assert np.allclose(rm.distances_from(int(start)), ref, rtol=1e-12)
        goals = rng.integers(0, rm.n_nodes, 6)
        result = rm.shortest_path(int(start), goals)
        best = np.min(ref[goals])
        if not np.isfinite(best):
            assert result is None
            continue
        path, cost = result
        assert path[0] == start and path[-1] in goals
        assert cost == pytest.approx(best, rel=1e-12)
        assert sum(rm._adj[a][b] for a, b in zip(path, path[1:])) == pytest.approx(cost, rel=1e-12)


def test_shortest_path_unreachable_and_trivial():
    rm = Roadmap(2, [1.0, 1.0])
    rm.add_nodes([[0, 0], [1, 0], [2, 0], [5, 5]])
    rm.add_edge(0, 1)
    rm.add_edge(1, 2)
    assert rm.shortest_path(0, [3]) is None
    assert rm.shortest_path(0, []) is None
    assert rm.shortest_path(0, [0]) == ([0], 0.0)
    path, cost = rm.shortest_path(0, [2, 3])
    assert path == [0, 1, 2] and cost == pytest.approx(2.0)


def test_edges_weights_and_duplicates():
    rm = Roadmap(2, [3.0, 1.0])
    rm.add_nodes([[0, 0], [1, 1]])
    assert rm.add_edge(0, 1)
    assert not rm.add_edge(1, 0) and not rm.add_edge(0, 0)
    assert rm.n_edges == 1 and rm.has_edge(1, 0)
    ids, w = rm.neighbors(0)
    assert ids.tolist() == [1] and w[0] == pytest.approx(np.hypot(3.0, 1.0))
    with pytest.raises(IndexError):
        rm.add_edge(0, 5)
    with pytest.raises(ValueError):
        Roadmap(2, [1.0, 0.0])
    with pytest.raises(ValueError):
        rm.add_nodes([[np.nan, 0.0]])


def test_stored_fovs_grow_with_nodes():
    rm = Roadmap(2, capacity=2)
    rm.add_nodes([[0, 0], [1, 1]], apex=[[0, 0, 1], [1, 1, 1]], axis=[[0, 0, 1], [1, 0, 0]])
    rm.add_nodes(np.zeros((5, 2)))  # reallocation
    assert rm.apex.shape == (7, 3) and np.isnan(rm.apex[2:]).all() and rm.apex[1].tolist() == [1, 1, 1]
    assert rm.axis[0].tolist() == [0, 0, 1] and np.isnan(rm.axis[2:]).all()


def test_save_load_round_trip(tmp_path):
    rng = np.random.default_rng(4)
    rm = _random_roadmap(rng, n=120, key="abc")
    _random_edges(rm, rng, 200)
    rm.set_flashlight([0, 5], rng.normal(size=(2, 3)), rng.normal(size=(2, 3)))
    path = tmp_path / "rm.npz"
    rm.save(path)
    back = Roadmap.load(path, "abc")
    assert np.array_equal(back.nodes, rm.nodes)
    assert np.array_equal(back.apex, rm.apex, equal_nan=True)
    assert [np.array_equal(a, b) for a, b in zip(back.edges, rm.edges)] == [True] * 3
    assert np.array_equal(back.distances_from(0), rm.distances_from(0))
    assert np.array_equal(back.nearest(rm.nodes[:5] + 0.01, 4)[0], rm.nearest(rm.nodes[:5] + 0.01, 4)[0])
    with pytest.raises(StaleCacheError):
        Roadmap.load(path, "other")
    data = path.read_bytes()
    (tmp_path / "cut.npz").write_bytes(data[:-40])
    with pytest.raises(CorruptCacheError):
        Roadmap.load(tmp_path / "cut.npz", "abc")


def test_roadmap_key_depends_on_scene_robot_and_extra(tmp_path):
    from types import SimpleNamespace

    from vistamp_ros.planning.roadmap import roadmap_key
    from vistamp_ros.planning.algorithms.vi_tree import load_vi_tree

    from .conftest import wall_window_scene

    robot = SimpleNamespace(name="r", lower=np.zeros(2), upper=np.ones(2), joint_weights=np.ones(2))
    other = SimpleNamespace(name="r", lower=np.zeros(2), upper=np.full(2, 2.0), joint_weights=np.ones(2))
    scene = wall_window_scene()
    k = roadmap_key(scene, robot, "prm|0.01")
    assert k == roadmap_key(wall_window_scene(), robot, "prm|0.01")
    assert len({k, roadmap_key(scene, other, "prm|0.01"), roadmap_key(scene, robot, "prm|0.02"),
                roadmap_key(wall_window_scene(extra_boxes=[[[0, 0, 0], [0.1, 0.1, 0.1]]]), robot, "prm|0.01")}) == 4
    rm = Roadmap(2, key=k)
    rm.add_nodes([[0.0, 0.0]])
    rm.save(tmp_path / "rm.npz")
    with pytest.raises(CorruptCacheError):  # a roadmap is not a VI-tree
        load_vi_tree(tmp_path / "rm.npz", k)


def test_shortest_path_respects_the_allowed_mask():
    rm = Roadmap(2, np.ones(2))
    ids = rm.add_nodes(np.array([[0.0, 0.0], [1.0, 0.0], [2.0, 0.0], [1.0, 1.0]]))
    for i, j in ((0, 1), (1, 2), (0, 3), (3, 2)):
        rm.add_edge(int(ids[i]), int(ids[j]))
    path, cost = rm.shortest_path(0, [2])
    assert path == [0, 1, 2] and cost == pytest.approx(2.0)
    path, cost = rm.shortest_path(0, [2], allowed=np.array([True, False, True, True]))
    assert path == [0, 3, 2] and cost == pytest.approx(2.0 * np.sqrt(2.0))
    assert rm.shortest_path(0, [2], allowed=np.array([True, False, True, False])) is None


def test_blocked_edges_are_avoided_and_not_saved(tmp_path):
    rm = Roadmap(2, np.ones(2), key="k")
    rm.add_nodes(np.array([[0.0, 0.0], [1.0, 0.0], [2.0, 0.0], [1.0, 1.0]]))
    for i, j in ((0, 1), (1, 2), (0, 3), (3, 2)):
        rm.add_edge(i, j)
    assert rm.shortest_path(0, [2])[0] == [0, 1, 2]
    rm.block_edge(2, 1)
    assert rm.n_blocked == 1 and rm.shortest_path(0, [2])[0] == [0, 3, 2]
    rm.block_edge(3, 2)
    assert rm.shortest_path(0, [2]) is None and rm.connected(0, 2)  # components keep blocked edges
    rm.save(tmp_path / "r.npz")
    back = Roadmap.load(tmp_path / "r.npz", "k")
    assert back.n_edges == 2 and not back.connected(0, 2)


def test_dijkstra_over_indexed_and_tail_edges_equals_scipy():
    """Edges added after the CSR was built live in the tail CSR until it outgrows its bound; the distances must be
    those of the whole graph at every step, and a blocked edge must count in both parts."""
    rng = np.random.default_rng(12)
    rm = _random_roadmap(rng, n=400)
    _random_edges(rm, rng, 900)
    rm.distances_from(0)  # builds the indexed CSR
    m0 = rm._csr[1]
    for step in range(6):
        rm.add_nodes(rng.uniform(-1, 1, (5, rm.dof)))
        for _ in range(40):
            a, b = rng.integers(0, rm.n_nodes, 2)
            rm.add_edge(int(a), int(b))
        u, v, w = rm.edges
        graph = coo_matrix((w, (u, v)), shape=(rm.n_nodes, rm.n_nodes)).tocsr()
        start = int(rng.integers(0, rm.n_nodes))
        assert np.allclose(rm.distances_from(start), dijkstra(graph, directed=False, indices=start), rtol=1e-12)
    assert rm._csr[1] == m0 < rm.n_edges  # the tail really was used
    u, v, w = rm.edges
    e = len(u) - 1  # block a tail edge: it must be avoided
    rm.block_edge(int(u[e]), int(v[e]))
    keep = np.arange(len(u)) != e
    graph = coo_matrix((w[keep], (u[keep], v[keep])), shape=(rm.n_nodes, rm.n_nodes)).tocsr()
    assert np.allclose(rm.distances_from(int(u[e])), dijkstra(graph, directed=False, indices=int(u[e])), rtol=1e-12)


def test_shortest_path_stays_in_the_joint_box():
    """A box over the configurations keeps Dijkstra off the nodes outside it (the session's winding limits)."""
    from vistamp_ros.planning.roadmap import JointBox

    rm = Roadmap(2, np.ones(2))
    ids = rm.add_nodes(np.array([[0.0, 0.0], [1.0, 0.0], [2.0, 0.0], [1.0, 1.0]]))
    for i, j in ((0, 1), (1, 2), (0, 3), (3, 2)):
        rm.add_edge(int(ids[i]), int(ids[j]))
    no_top = JointBox(np.array([-1.0, -1.0]), np.array([3.0, 0.5]))  # node 3 (y = 1) is outside
    np.testing.assert_array_equal(no_top(rm.nodes), [True, True, True, False])
    path, cost = rm.shortest_path(0, [2], box=no_top)
    assert path == [0, 1, 2] and cost == pytest.approx(2.0)
    no_middle = JointBox(np.array([-1.0, -1.0]), np.array([0.5, 2.0]))  # x <= 0.5: nodes 1 and 2 outside
    assert rm.shortest_path(0, [2], box=no_middle) is None  # the goal itself is outside
    top_only = JointBox(np.array([-1.0, -1.0]), np.array([3.0, 2.0]))
    path, cost = rm.shortest_path(0, [2], allowed=np.array([True, False, True, True]), box=top_only)
    assert path == [0, 3, 2] and cost == pytest.approx(2.0 * np.sqrt(2.0))
    start_outside = JointBox(np.array([0.5, -1.0]), np.array([3.0, 2.0]))  # the start is always allowed
    path, _ = rm.shortest_path(0, [2], box=start_outside)
    assert path[0] == 0 and path[-1] == 2


def test_reachable_within_a_box_is_not_the_union_find_component():
    """Nodes 0 and 2 are in one component only through node 1, outside the box: reachable() within the box says
    no until an edge inside the box joins them; without a box it is the component."""
    from vistamp_ros.planning.roadmap import JointBox

    rm = Roadmap(2, np.ones(2))
    rm.add_nodes(np.array([[0.0, 0.0], [5.0, 0.0], [1.0, 0.0], [9.0, 9.0]]))
    rm.add_edge(0, 1)
    rm.add_edge(1, 2)
    box = JointBox(np.array([-1.0, -1.0]), np.array([2.0, 1.0]))
    assert rm.connected(0, 2)
    np.testing.assert_array_equal(rm.reachable(0), [True, True, True, False])
    np.testing.assert_array_equal(rm.reachable(0, box), [True, False, False, False])
    rm.add_edge(0, 2)
    np.testing.assert_array_equal(rm.reachable(0, box), [True, False, True, False])
    np.testing.assert_array_equal(rm.reachable(1, box), [True, True, True, False])  # the start is always in


def test_counting_sort_csr_matches_a_stable_argsort():
    from vistamp_ros.planning.roadmap import _csr

    rng = np.random.default_rng(3)
    n = 500
    src, dst = rng.integers(0, n - 1, 4000), rng.integers(0, n, 4000)  # node n - 1 has no edges
    w = rng.random(4000)
    indptr, idx, ww = _csr(src, dst, w, n)
    order = np.argsort(src, kind="stable")
    np.testing.assert_array_equal(indptr, np.concatenate([[0], np.cumsum(np.bincount(src, minlength=n))]))
    np.testing.assert_array_equal(idx, dst[order])
    np.testing.assert_array_equal(ww, w[order])
    assert indptr[-1] == indptr[-2] == 4000
