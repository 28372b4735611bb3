"""Edge discretisation shared by both collision tiers (pure numpy; no collision logic here).

An edge q0 -> q1 is the straight joint-space segment q(t) = q0 + t (q1 - q0), t in [0, 1] (no angle wrapping:
the planners interpolate linearly too).  It is checked at n + 1 states t = i / n with

    n = max(1, ceil(d(q0, q1) / max_step)),  d = max( |dq_j| over revolute joints,  |(dx, dy)| of the base ),

so between consecutive checked states no revolute joint turns more than ``max_step`` rad and the base
translates at most ``max_step`` m.  This is the paper's 0.01 resolution "in joint-space units" read as an
L-infinity bound (base x/y taken together as one translation); the planners' joint weights are a
nearest-neighbour metric and are deliberately not used to coarsen the check.

Also ``floor_exempt_links``, the links exempt from the floor bound in both tiers.
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np


def check_state_array(robot, Q, what: str = "Q") -> np.ndarray:
    """``Q`` as a C-contiguous float64 (N, dof) array; raises ValueError naming the problem."""
    arr = np.asarray(Q, dtype=np.float64)
    if arr.ndim == 1:
        arr = arr[None, :]
    if arr.ndim != 2 or arr.shape[1] != robot.dof:
        raise ValueError(f"{what}: expected shape (N, {robot.dof}) for robot {robot.name!r}, got {np.shape(Q)}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{what}: non-finite joint values")
    return np.ascontiguousarray(arr)


def edge_distance(robot, dq: np.ndarray) -> np.ndarray:
    """(E,) L-infinity step metric of joint differences ``dq (E, dof)`` (see module docstring)."""
    dq = np.abs(np.atleast_2d(dq))
    nb = int(getattr(robot, "n_base", 0))
    if nb >= 2:  # base_x, base_y (prismatic) first, then base_yaw and the arm (revolute)
        trans = np.hypot(dq[:, 0], dq[:, 1])
        rest = dq[:, 2:].max(axis=1) if dq.shape[1] > 2 else np.zeros(len(dq))
        return np.maximum(trans, rest)
    return dq.max(axis=1)


def edge_steps(robot, q0, q1, max_step: float) -> np.ndarray:
    """(E,) number of segments n per edge for ``q0, q1 (E, dof)``."""
    if not (max_step > 0 and np.isfinite(max_step)):
        raise ValueError(f"max_step must be positive and finite, got {max_step}")
    d = edge_distance(robot, np.asarray(q1) - np.asarray(q0))
    return np.maximum(1, np.ceil(d / max_step - 1e-12)).astype(np.int64)


def edge_steps_one(robot, q0: np.ndarray, q1: np.ndarray, max_step: float) -> int:
    """``edge_steps`` of one edge q0 -> q1 (dof,), in scalar arithmetic (it runs per edge in the RRT loops)."""
    if not (max_step > 0 and math.isfinite(max_step)):
        raise ValueError(f"max_step must be positive and finite, got {max_step}")
    dq = [abs(b - a) for a, b in zip(q0.tolist(), q1.tolist())]
    if int(getattr(robot, "n_base", 0)) >= 2:
        d = max([math.hypot(dq[0], dq[1])] + dq[2:])
    else:
        d = max(dq)
    return max(1, math.ceil(d / max_step - 1e-12))


@lru_cache(maxsize=4096)
def _bisection_order(n: int) -> tuple[int, ...]:
    order = [n, 0]
    queue = [(0, n)]
    head = 0
    while head < len(queue):  # breadth-first halving: the van der Corput order on the grid i / n
        a, b = queue[head]
        head += 1
        if b - a < 2:
            continue
        m = (a + b) // 2
        order.append(m)
        queue.append((a, m))
        queue.append((m, b))
    return tuple(order)


def bisection_order(n: int) -> np.ndarray:
    """Indices 0..n, each once: the end state n, the start 0, then midpoints level by level (coarse first)."""
    return np.asarray(_bisection_order(int(n)), dtype=np.int64)


def interpolate(q0: np.ndarray, q1: np.ndarray, idx: np.ndarray, n: int) -> np.ndarray:
    """States q0 + (idx / n) (q1 - q0), shape (len(idx), dof); idx = n gives q1 exactly."""
    t = (np.asarray(idx, dtype=np.float64) / n)[:, None]
    out = q0[None, :] + t * (q1 - q0)[None, :]
    out[np.asarray(idx) == n] = q1
    return out


def floor_exempt_links(robot, fk, n_samples: int = 16, seed: int = 0) -> np.ndarray:
    """(L,) bool: links whose height profile cannot change -- the third row of their world pose (R[2, :], t_z) is
    the same in every configuration (base links; links turning only about vertical axes, e.g. the shoulder).

    Their lowest point is a constant of the design (the base box stands on the floor, its cover pokes below it),
    so both tiers skip the floor (lower z) bound for them; every other link must stay above it."""
    rng = np.random.default_rng(seed)
    lo = np.where(np.isfinite(robot.lower), robot.lower, -np.pi)
    hi = np.where(np.isfinite(robot.upper), robot.upper, np.pi)
    P = np.asarray(fk(robot, rng.uniform(lo, hi, (n_samples, robot.dof))))
    return np.all(np.abs(P[:, :, 2, :] - P[:1, :, 2, :]) < 1e-9, axis=(0, 2))
