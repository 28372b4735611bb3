"""The robot's collision primitives packed into the flat arrays the fast kernels take (see ``kernels.py``)."""

from __future__ import annotations

import numpy as np


def bounding_ball(balls: np.ndarray, points: np.ndarray) -> tuple[np.ndarray, float]:
    """A ball (centre, radius) containing the balls (K,4) and points (M,3): centred on their joint AABB."""
    if not len(balls) and not len(points):
        return np.zeros(3), 0.0
    lo = np.concatenate([balls[:, :3] - balls[:, 3:], points]).min(0)
    hi = np.concatenate([balls[:, :3] + balls[:, 3:], points]).max(0)
    c = 0.5 * (lo + hi)
    r = max(np.max(np.linalg.norm(balls[:, :3] - c, axis=1) + balls[:, 3], initial=0.0),
            np.max(np.linalg.norm(points - c, axis=1), initial=0.0))
    return c, float(r)


def pack_robot(robot, fk, floor_exempt: np.ndarray, pad: float, use_link_boxes: bool) -> dict:
    """Balls sorted by link (``sph (S,4)``, ``link_start (L+1,)``), link boxes (``rbox_c/rbox_h (B,3)``,
    ``box_start``), floor flags, per-link bounding balls and the self pairs; every size grown by ``pad``."""
    link = np.asarray(robot.spheres_link, dtype=np.int64)
    local = np.asarray(robot.spheres_local, dtype=np.float64).reshape(-1, 3)
    radius = np.asarray(robot.spheres_radius, dtype=np.float64)
    if not (len(link) == len(local) == len(radius)) or len(link) == 0:
        raise ValueError(f"FastChecker: robot {robot.name!r} has an empty or inconsistent sphere cover")
    if not (np.all(np.isfinite(local)) and np.all(radius >= 0)):
        raise ValueError(f"FastChecker: robot {robot.name!r} has non-finite or negative cover spheres")
    n_links = np.asarray(fk(robot, np.clip(np.zeros((1, robot.dof)), robot.lower, robot.upper))).shape[1]
    if link.min() < 0 or link.max() >= n_links:
        raise ValueError(f"FastChecker: spheres_link refers to links outside 0..{n_links - 1}")
    link_boxes = dict(getattr(robot, "link_boxes", {}) or {}) if use_link_boxes else {}

    keep = ~np.isin(link, list(link_boxes))
    order = np.argsort(link[keep], kind="stable")
    sl = link[keep][order]
    out = {"sph": np.ascontiguousarray(np.c_[local[keep][order], radius[keep][order] + pad]),
           "floor": np.ascontiguousarray(~floor_exempt[sl]),
           "link_start": np.searchsorted(sl, np.arange(n_links + 1)).astype(np.int64)}
    bl = np.array(sorted(link_boxes), dtype=np.int64)
    out["rbox_c"] = np.array([link_boxes[k][0] for k in bl], dtype=np.float64).reshape(-1, 3)
    out["rbox_h"] = np.array([link_boxes[k][1] for k in bl], dtype=np.float64).reshape(-1, 3) + pad
    out["rbox_floor"] = np.ascontiguousarray(~floor_exempt[bl]) if len(bl) else np.zeros(0, dtype=np.bool_)
    out["box_start"] = np.searchsorted(bl, np.arange(n_links + 1)).astype(np.int64)

    bc, br = np.zeros((n_links, 3)), np.zeros(n_links)
    for lk in range(n_links):
        balls = out["sph"][out["link_start"][lk]:out["link_start"][lk + 1]]
        corners = [c + h * (2 * np.array(sg) - 1) for c, h in zip(out["rbox_c"][bl == lk], out["rbox_h"][bl == lk])
                   for sg in np.ndindex(2, 2, 2)]
        bc[lk], br[lk] = bounding_ball(balls, np.array(corners).reshape(-1, 3))
    out["link_bc"], out["link_br"] = bc, br
    pairs = np.asarray(getattr(robot, "self_collision_pairs", np.zeros((0, 2))), dtype=np.int64).reshape(-1, 2)
    if len(pairs) and (pairs.min() < 0 or pairs.max() >= n_links):
        raise ValueError("FastChecker: self_collision_pairs refer to unknown links")
    out["pairs"] = np.ascontiguousarray(pairs)
    return out
