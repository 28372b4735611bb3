"""Timings and accuracy of the two collision tiers: ``python -m vistamp_ros.collision.bench [robot] [scene]``.

``kernel_timings`` measures (wall clock, this process, after a warm-up that also triggers JIT):

* ``fast_us_single``: ``FastChecker.state_valid`` per call (Python + FK + kernel);
* ``fast_us_batch``: ``FastChecker.states_valid`` on N states, per state (FK batch + kernel), one core;
  ``fast_us_batch_parallel`` the same with the prange kernel;
* ``exact_us_batch`` / ``exact_us_single``: ``ExactChecker.states_valid`` per state, batched / one at a time;
* ``false_positive_rate``: among states the exact tier calls free, the fraction the fast tier rejects;
  ``misses``: states fast calls free but exact does not (must be 0);
* ``fast_us_edge`` / ``exact_us_edge``: per edge between random free states ``edge_len`` apart (L-inf), at
  each tier's default resolution (0.01 / 0.005), with ``*_states_per_edge`` the mean number of states checked.
"""

from __future__ import annotations

import sys
import time

import numpy as np

from vistamp_ros.collision.exact import ExactChecker
from vistamp_ros.collision.fast import FastChecker


def sample_states(robot, scene, n: int, rng, inner: tuple | None = None) -> np.ndarray:
    """Arm joints uniform in limits; base x, y uniform in the workspace (half of them in ``inner`` = (lo, hi)
    xy box when given, e.g. the rooms, so that many states are near obstacles); yaw uniform in limits."""
    Q = rng.uniform(robot.lower, robot.upper, (n, robot.dof))
    if int(getattr(robot, "n_base", 0)) >= 2:
        lo, hi = np.asarray(scene.workspace_lo[:2]), np.asarray(scene.workspace_hi[:2])
        Q[:, :2] = rng.uniform(lo, hi, (n, 2))
        if inner is not None:
            k = n // 2
            Q[:k, :2] = rng.uniform(inner[0], inner[1], (k, 2))
    return Q


def _per_call_us(fn, items, repeats: int = 3) -> float:
    """Mean time per call over ``items``, best of ``repeats`` passes (the machine may be shared)."""
    best = np.inf
    for _ in range(repeats):
        t = time.perf_counter()
        for it in items:
            fn(*it)
        best = min(best, time.perf_counter() - t)
    return best / max(len(items), 1) * 1e6


def _batch_us(fn, arg, n: int, repeats: int = 3) -> float:
    best = np.inf
    for _ in range(repeats):
        t = time.perf_counter()
        fn(arg)
        best = min(best, time.perf_counter() - t)
    return best / n * 1e6


def kernel_timings(robot, scene, n_states: int = 5000, n_edges: int = 200, edge_len: float = 0.5,
                   seed: int = 0, inner: tuple | None = None, fk=None) -> dict:
    rng = np.random.default_rng(seed)
    fast, exact = FastChecker(robot, scene, fk=fk), ExactChecker(robot, scene, fk=fk)
    Q = sample_states(robot, scene, n_states, rng, inner)
    fast.states_valid(Q[:300]), fast.state_valid(Q[0]), exact.states_valid(Q[:10])  # warm-up / JIT
    fast.edge_valid(Q[0], Q[1])
    out: dict = {"robot": robot.name, "scene": scene.name, "n_states": n_states,
                 "n_spheres": int(len(robot.spheres_radius)), "grid_cell": fast.grid.cell_size,
                 "n_obstacles": fast.grid.n_objects}

    f = fast.states_valid(Q)
    out["fast_us_batch"] = _batch_us(fast.states_valid, Q, n_states)
    par = FastChecker(robot, scene, fk=fk, parallel_threshold=1)
    par.states_valid(Q[:300])
    out["fast_us_batch_parallel"] = _batch_us(par.states_valid, Q, n_states)
    out["fast_us_single"] = _per_call_us(fast.state_valid, [(q,) for q in Q[:2000]])
    e = exact.states_valid(Q)
    out["exact_us_batch"] = _batch_us(exact.states_valid, Q, n_states, repeats=1)
    out["exact_us_single"] = _per_call_us(exact.state_valid, [(q,) for q in Q[:300]], repeats=1)
    out["exact_free_fraction"] = float(e.mean())
    out["misses"] = int(np.sum(f & ~e))
    out["false_positive_rate"] = float(np.sum(~f & e) / max(np.sum(e), 1))

    free = Q[f & e]
    if len(free) >= 2:
        a = free[rng.integers(len(free), size=n_edges)]
        d = rng.normal(size=a.shape)
        d *= edge_len / np.max(np.abs(d), axis=1, keepdims=True)
        b = np.clip(a + d, robot.lower, robot.upper)
        pairs = list(zip(a, b))
        n0 = fast.n_state_checks
        out["fast_us_edge"] = _per_call_us(fast.edge_valid, pairs)
        out["fast_states_per_edge"] = (fast.n_state_checks - n0) / len(pairs) / 3
        out["fast_us_edge_batched"] = _per_call_us(fast.edges_valid, [(a, b)]) / len(pairs)
        k = min(len(pairs), 40)
        n0 = exact.n_state_checks
        out["exact_us_edge"] = _per_call_us(exact.edge_valid, pairs[:k], repeats=1)
        out["exact_states_per_edge"] = (exact.n_state_checks - n0) / k
        out["fast_edge_free_fraction"] = float(np.mean([fast.edge_valid(p, q) for p, q in pairs]))
    return out


def main(argv: list[str]) -> None:  # pragma: no cover - manual tool
    from vistamp_ros.robot.model import load_robot
    from vistamp_ros.scene.loader import load_scene

    robot = load_robot(argv[0] if argv else "ur5_mobile")
    scene = load_scene(argv[1] if len(argv) > 1 else "double_room")
    c, h = 0.5 * (scene.workspace_lo[:2] + scene.workspace_hi[:2]), 0.25 * (scene.workspace_hi[:2] - scene.workspace_lo[:2])
    inner = (c - h, c + h) if robot.n_base else None  # half the bases in the central half of the workspace
    for k, v in kernel_timings(robot, scene, inner=inner).items():
        print(f"{k:28s} {v:.4g}" if isinstance(v, float) else f"{k:28s} {v}")


if __name__ == "__main__":  # pragma: no cover
    main(sys.argv[1:])
