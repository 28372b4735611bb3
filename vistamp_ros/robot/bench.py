"""Kernel timings of the robot layer, for the benchmark command (`kernel_timings(robot) -> dict`).

Figures are wall-clock medians over a few repetitions on this machine; nothing here asserts a speed.
"""

from __future__ import annotations

import time

import numpy as np

from vistamp_ros.robot import ik
from vistamp_ros.robot import kinematics as K


def _median_time(fn, repeat: int) -> float:
    fn()  # warm-up (JIT, caches)
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return float(np.median(times))


def kernel_timings(robot, n_batch: int = 10_000, n_ik: int = 300, seed: int = 0, repeat: int = 5) -> dict:
    """Microbenchmarks: FK batch (µs per configuration, `n_batch` states), sphere centres batch, flashlight rays,
    analytic arm IK (calls/s and solutions per call) and `ik_flashlight` (ms per call)."""
    rng = np.random.default_rng(seed)
    Q = robot.sample(rng, n_batch)
    t_fk = _median_time(lambda: K.link_poses_batch(robot, Q), repeat)
    t_sph = _median_time(lambda: K.sphere_centers_batch(robot, Q), repeat)
    t_ray = _median_time(lambda: K.flashlight_rays(robot, Q), repeat)
    q1 = Q[0]
    t_fk1 = _median_time(lambda: [K.link_poses(robot, q1) for _ in range(1000)], repeat) / 1000

    nb = robot.n_base
    T_arm = np.linalg.inv(K.frame_poses_batch(robot, Q[:n_ik], [robot.armbase_frame])[:, 0]) @ K.frame_poses_batch(
        robot, Q[:n_ik], [robot.tool0_frame]
    )[:, 0]
    counts = []

    def run_ik(variants):
        counts.clear()
        for T in T_arm:
            counts.append(len(ik.arm_ik(robot, T, variants)))

    t_ik = _median_time(lambda: run_ik("all"), repeat)
    sol_all = float(np.mean(counts))
    t_ik1 = _median_time(lambda: run_ik("one"), repeat)
    sol_one = float(np.mean(counts))

    apex, axis = K.flashlight_rays(robot, Q[:20])
    n_fl = []

    def run_fl():
        n_fl.clear()
        r = np.random.default_rng(seed)
        for a, x in zip(apex, axis):
            n_fl.append(len(ik.ik_flashlight(robot, a, x, r)))

    t_fl = _median_time(run_fl, max(1, repeat // 2))
    return {
        "robot": robot.name,
        "dof": robot.dof,
        "n_links": len(robot.link_names),
        "n_spheres": int(len(robot.spheres_radius)),
        "fk_batch_us_per_cfg": 1e6 * t_fk / n_batch,
        "fk_single_us": 1e6 * t_fk1,
        "sphere_centers_batch_us_per_cfg": 1e6 * t_sph / n_batch,
        "flashlight_rays_us_per_cfg": 1e6 * t_ray / n_batch,
        "arm_ik_calls_per_s": n_ik / t_ik,
        "arm_ik_solutions_per_call": sol_all,
        "arm_ik_one_calls_per_s": n_ik / t_ik1,
        "arm_ik_one_solutions_per_call": sol_one,
        "ik_flashlight_ms_per_call": 1e3 * t_fl / len(apex),
        "ik_flashlight_solutions_per_call": float(np.mean(n_fl)),
        "n_base": nb,
    }


if __name__ == "__main__":  # python -m vistamp_ros.robot.bench
    from vistamp_ros.robot import load_robot

    for name in ("ur5_mobile", "ur5_fixed"):
        for k, v in kernel_timings(load_robot(name)).items():
            print(f"{name:11s} {k:34s} {v:.3f}" if isinstance(v, float) else f"{name:11s} {k:34s} {v}")
