"""The Visibility Integrity Roadmap's workspace clustering (Zhi et al., RA-L 2019), random-sampling variant.

The VIR baseline of the paper samples free workspace points, clusters them greedily while the clusters keep a high
visibility integrity (the IoU of their members' visibility sets), links clusters that see each other, and answers a
query by voting among the target's nearest samples. The paper adapts it to a manipulator by using the retrieved
points as beam-apex positions, lifted to configurations by IK exactly like FOV-PRM's VI-tree samples.

Parameters follow the authors' benchmark code: 12000 workspace samples, clusters grown while IoU >= 0.7,
links from 100 random member pairs, a 7-NN vote.

The clusters depend on the loaded scene and the options only, so they are cached like the VI-tree
(``save_vir_clusters`` / ``load_vir_clusters``, keyed by ``vir_clusters_key``) and built once per scene.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np
from scipy.spatial import cKDTree

from vistamp_ros.geometry.primitives import Sphere
from vistamp_ros.planning.cache_io import CorruptCacheError, cache_key, load_npz_checked, save_npz_atomic
from vistamp_ros.scene.model import Scene


@dataclass(frozen=True)
class VIROptions:
    n_samples: int = 12000  # workspace samples (authors' VIR baseline)
    n_reference: int = 600  # points whose visibility forms each sample's visibility set
    iou_threshold: float = 0.7  # grow a cluster while its VI (IoU of visibility sets) stays >= 0.7
    link_pairs: int = 100  # member pairs tested per cluster pair
    link_fraction: float = 0.5  # clusters are linked when at least this share of the pairs see each other
    vote_k: int = 7  # k nearest samples of the target vote for its clusters
    max_cluster_size: int = 400
    link_range: float = 3.5  # cluster pairs farther apart than the 3 m beam (+ margin) are not linked
    seed: int = 0  # the clustering's generator: one scene, one seed, one set of clusters


@dataclass
class VIRClusters:
    points: np.ndarray  # (N,3) free workspace samples
    labels: np.ndarray  # (N,) cluster of each sample
    links: np.ndarray  # (C,C) bool, symmetric: clusters that see each other
    kdtree: cKDTree

    @property
    def n_clusters(self) -> int:
        return len(self.links)


def _free_points(scene: Scene, occluder, n: int, rng: np.random.Generator) -> np.ndarray:
    """Uniform workspace points outside every obstacle (a point inside a box blocks every ray from itself)."""
    out = []
    total = 0
    while total < n:
        cand = rng.uniform(scene.workspace_lo, scene.workspace_hi, size=(2 * n, 3))
        inside = np.zeros(len(cand), dtype=bool)
        for lo, hi in scene.boxes:
            inside |= np.all((cand >= lo) & (cand <= hi), axis=1)
        for s in scene.spheres:
            inside |= np.linalg.norm(cand - s[:3], axis=1) <= s[3]
        cand = cand[~inside]
        out.append(cand)
        total += len(cand)
    return np.concatenate(out)[:n]


def build_vir_clusters(scene: Scene, occluder, options: VIROptions, rng: np.random.Generator) -> VIRClusters:
    points = _free_points(scene, occluder, options.n_samples, rng)
    reference = points[rng.choice(len(points), size=min(options.n_reference, len(points)), replace=False)]
    # visibility sets: vis[i, j] = sample i sees reference point j
    vis = np.empty((len(points), len(reference)), dtype=bool)
    for j, ref in enumerate(reference):
        vis[:, j] = occluder.segments_clear_from(ref, points)
    labels = np.full(len(points), -1, dtype=np.int64)
    tree = cKDTree(points)
    n_clusters = 0
    for seed in rng.permutation(len(points)):
        if labels[seed] >= 0:
            continue
        inter = vis[seed].copy()
        union = vis[seed].copy()
        labels[seed] = n_clusters
        size = 1
        _, neighbours = tree.query(points[seed], k=min(options.max_cluster_size, len(points)))
        for nb in np.atleast_1d(neighbours)[1:]:
            if labels[nb] >= 0:
                continue
            new_inter = inter & vis[nb]
            new_union = union | vis[nb]
            u = np.count_nonzero(new_union)
            if u and np.count_nonzero(new_inter) / u < options.iou_threshold:
                break
            inter, union = new_inter, new_union
            labels[nb] = n_clusters
            size += 1
        n_clusters += 1
    links = _link_clusters(points, labels, n_clusters, occluder, options, rng)
    return VIRClusters(points=points, labels=labels, links=links, kdtree=tree)


def _link_clusters(points, labels, n_clusters, occluder, options, rng) -> np.ndarray:
    """Clusters a and b are linked when at least ``link_fraction`` of ``link_pairs`` random (member of a, member
    of b) segments are clear. The members are drawn uniformly with replacement, vectorised over chunks of pairs
    (a Python loop of ``rng.choice`` per pair took most of a double-room build; same distribution)."""
    counts = np.bincount(labels, minlength=n_clusters)
    by_cluster = np.argsort(labels, kind="stable")  # members of cluster c: by_cluster[starts[c]:starts[c] + counts[c]]
    starts = np.concatenate([[0], np.cumsum(counts)[:-1]])
    centroids = np.zeros((n_clusters, 3))
    np.add.at(centroids, labels, points)
    centroids /= np.maximum(counts, 1)[:, None]
    # Only clusters within beam range of each other can matter to a query: skip the far pairs (and empty clusters).
    pairs = cKDTree(centroids).query_pairs(options.link_range, output_type="ndarray").reshape(-1, 2)
    pairs = pairs[(counts[pairs[:, 0]] > 0) & (counts[pairs[:, 1]] > 0)]
    links = np.eye(n_clusters, dtype=bool)
    if not len(pairs):
        return links
    k = options.link_pairs
    share = np.empty(len(pairs))
    step = max(1, (1 << 21) // k)  # cluster pairs per chunk: ~2M segments, bounded memory
    for lo in range(0, len(pairs), step):
        chunk = pairs[lo:lo + step]

        def draw(side, chunk=chunk):
            c = chunk[:, side, None]
            pick = np.minimum((rng.random((len(chunk), k)) * counts[c]).astype(np.int64), counts[c] - 1)
            return by_cluster[starts[c] + pick].reshape(-1)

        clear = occluder.segments_clear(points[draw(0)], points[draw(1)])
        share[lo:lo + step] = np.asarray(clear, dtype=np.float64).reshape(len(chunk), k).mean(axis=1)
    linked = pairs[share >= options.link_fraction]
    links[linked[:, 0], linked[:, 1]] = links[linked[:, 1], linked[:, 0]] = True
    return links


def sample_goal_positions(clusters: VIRClusters, target: Sphere, n: int, rng: np.random.Generator,
                          options: VIROptions, beam_range: float,
                          distances: tuple[float, float] | None = None) -> np.ndarray:
    """Apex positions from clusters linked to the clusters voted for by the target's 7 nearest samples, within
    ``distances`` (d_lo, d_hi) of its centre (default: [0, range - r])."""
    _, nearest = clusters.kdtree.query(target.center, k=options.vote_k)
    votes = np.bincount(clusters.labels[np.atleast_1d(nearest)], minlength=clusters.n_clusters)
    target_clusters = np.flatnonzero(votes == votes.max())
    seeing = np.flatnonzero(clusters.links[target_clusters].any(axis=0))
    member = np.isin(clusters.labels, seeing)
    d_lo, d_hi = (0.0, beam_range - target.radius) if distances is None else distances
    dist = np.linalg.norm(clusters.points - target.center, axis=1)
    member &= (dist >= d_lo) & (dist <= d_hi)
    candidates = clusters.points[member]
    if len(candidates) == 0:
        return np.zeros((0, 3))
    return candidates[rng.choice(len(candidates), size=n)]


VIR_FORMAT = 1


def vir_clusters_key(scene: Scene, options: VIROptions) -> str:
    """Cache key: the scene's geometry hash and every option that changes the clusters (seed included)."""
    return cache_key("vir_clusters", VIR_FORMAT, scene.content_hash(), asdict(options))


def save_vir_clusters(clusters: VIRClusters, path, key: str) -> str | None:
    """Atomic npz: the samples, their cluster labels and the linked cluster pairs (i < j); returns as
    ``save_npz_atomic``."""
    i, j = np.nonzero(np.triu(clusters.links, 1))
    return save_npz_atomic(path, dict(kind=np.str_("vir_clusters"), format_version=np.int64(VIR_FORMAT),
                                      key=np.str_(key), points=clusters.points, labels=clusters.labels,
                                      n_clusters=np.int64(clusters.n_clusters), link_i=i.astype(np.int64),
                                      link_j=j.astype(np.int64)))


def load_vir_clusters(path, expected_key: str) -> VIRClusters:
    """Inverse of ``save_vir_clusters``, every array checked (``StaleCacheError`` / ``CorruptCacheError``)."""
    a = load_npz_checked(path, expected_key, "vir_clusters", VIR_FORMAT)
    try:
        points, labels, n = a["points"], a["labels"], int(a["n_clusters"])
        i, j = a["link_i"], a["link_j"]
        ok = (points.ndim == 2 and points.shape[1] == 3 and len(points) > 0 and labels.shape == (len(points),)
              and np.all(np.isfinite(points)) and n >= 1 and labels.min() >= 0 and labels.max() < n
              and i.shape == j.shape and (len(i) == 0 or (min(i.min(), j.min()) >= 0 and max(i.max(), j.max()) < n)))
        if not ok:
            raise ValueError("inconsistent or non-finite arrays")
        links = np.eye(n, dtype=bool)
        links[i, j] = links[j, i] = True
    except (KeyError, TypeError, ValueError) as exc:
        raise CorruptCacheError(f"{path}: malformed vir_clusters cache ({exc})") from exc
    return VIRClusters(points=points, labels=labels.astype(np.int64), links=links, kdtree=cKDTree(points))
