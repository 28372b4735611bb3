"""The compiled VI-tree node classifier against a plain re-derivation: the same sample streams, every ray cast."""

from __future__ import annotations

import numba
import numpy as np
import pytest

from vistamp_ros.planning.algorithms import vi_tree as V
from vistamp_ros.scene.solids import SolidTester
from vistamp_ros.planning.algorithms.vi_tree import VITreeOptions, build_vi_tree

MASK = (1 << 64) - 1


def _stream(seed: int):
    """splitmix64 (Steele et al. 2014) in plain Python integers: the doubles in [0, 1) the kernel draws."""
    state = seed
    while True:
        state = (state + 0x9E3779B97F4A7C15) & MASK
        z = state
        z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & MASK
        z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & MASK
        z ^= z >> 31
        yield (z >> 11) * (1.0 / 9007199254740992.0)


def _reference(lo, hi, seed, scene, occluder, opt: VITreeOptions):
    """Alg. 2's decision for one (non-small) box, written out: draw, drop points in obstacles, cast every ray."""
    solid = SolidTester(scene)
    u = _stream(seed)
    if solid.box_in_single_obstacle(lo, hi):
        return True, True, np.nan, 0.5 * (lo + hi)
    s_in = np.array([[lo[a] + next(u) * (hi[a] - lo[a]) for a in range(3)] for _ in range(opt.n_inside)])
    s_in = s_in[~solid.contains(s_in)]
    centre = 0.5 * (lo + hi)
    rep = centre if not solid.contains(centre)[0] else s_in[np.argmin(np.sum((s_in - centre) ** 2, axis=1))]
    R, need = opt.beam_range, opt.n_outside
    rlo = np.maximum(lo - R, scene.workspace_lo)
    rhi = np.minimum(hi + R, scene.workspace_hi)
    s_out = np.zeros((0, 3))
    for _ in range(8):
        cand = np.array([[rlo[a] + next(u) * (rhi[a] - rlo[a]) for a in range(3)] for _ in range(2 * need)])
        in_box = np.all((cand >= lo) & (cand < hi), axis=1)
        d = np.maximum(np.maximum(lo - cand, cand - hi), 0.0)
        cand = cand[~in_box & (np.sum(d * d, axis=1) <= R * R)]
        s_out = np.concatenate([s_out, cand[~solid.contains(cand)]])[:need]
        if len(s_out) >= need:
            break
    vis = occluder.clear_matrix(s_in, s_out)
    seen_any, seen_all = vis.any(axis=0), vis.all(axis=0)
    score = 1.0 if not seen_any.any() else np.count_nonzero(seen_all & seen_any) / np.count_nonzero(seen_any)
    return score > opt.tau, False, score, rep


@pytest.mark.parametrize("shortcuts", [True, False])
def test_classify_nodes_equals_a_plain_re_derivation(wall_scene, wall_occluder, shortcuts):
    opt = VITreeOptions(n_samples=160, min_side=0.05, geometric_shortcuts=shortcuts)
    builder = V._Builder(wall_scene, wall_occluder, opt, np.random.default_rng(0))
    rng = np.random.default_rng(5)
    lo = rng.uniform([0, 0, 0], [3.4, 3.4, 2.0], size=(40, 3))
    boxes = np.stack([lo, lo + rng.uniform(0.2, 0.9, size=(40, 3))], axis=1)
    boxes[0] = [[0.5, 0.5, 0.5], [0.9, 0.9, 1.0]]  # inside the pillar: a solid leaf
    boxes[1] = [[0.7, 0.7, 0.5], [1.2, 1.2, 1.0]]  # centre inside the pillar: the nearest free sample represents it
    seeds = rng.integers(0, 2**63, size=40, dtype=np.uint64)
    leaf, solid, score, rep, counters = builder.classify(boxes, np.zeros(40, dtype=np.int64), seeds)
    decisions = {True: 0, False: 0}
    for i in range(40):
        want_leaf, want_solid, want_score, want_rep = _reference(boxes[i, 0], boxes[i, 1], int(seeds[i]), wall_scene,
                                                       wall_occluder, opt)
        assert (leaf[i], solid[i]) == (want_leaf, want_solid), i
        assert np.array_equal(rep[i], want_rep), i
        if want_leaf and not want_solid:  # a leaf's score is exact; a split node's is an upper bound <= tau
            assert score[i] == pytest.approx(want_score, abs=1e-12), i
        elif not want_leaf:
            assert want_score - 1e-12 <= score[i] <= opt.tau + 1e-12, i
        decisions[bool(want_leaf)] += 1
    assert decisions[True] >= 3 and decisions[False] >= 3 and solid[0]  # both outcomes were exercised
    assert not np.array_equal(rep[1], boxes[1].mean(axis=0))
    assert (counters[:, 1].sum() > 0) == shortcuts


def test_tree_does_not_depend_on_the_thread_count(wall_scene, wall_occluder):
    if numba.config.NUMBA_NUM_THREADS < 2:
        pytest.skip("numba has a single thread here: nothing to compare")
    opt = VITreeOptions(n_samples=200, min_side=0.3, seed=2)
    before = numba.get_num_threads()
    try:
        numba.set_num_threads(1)
        one = build_vi_tree(wall_scene, wall_occluder, opt)
        numba.set_num_threads(2)
        two = build_vi_tree(wall_scene, wall_occluder, opt)
    finally:
        numba.set_num_threads(before)
    for name in ("boxes", "is_leaf", "is_solid", "leaf_points", "leaf_vis_packed"):
        assert np.array_equal(getattr(one, name), getattr(two, name)), name
    assert np.array_equal(one.score, two.score, equal_nan=True)
