"""Kernel micro-benchmarks (``--experiment kernels``): FK / IK, collision tiers, occlusion, on ur5_mobile /
double_room, via the layers' own ``kernel_timings``. Figures are wall-clock on a shared machine: indicative only."""

from __future__ import annotations

import time

import numpy as np


def run_kernels(robot_name: str = "ur5_mobile", scene_name: str = "double_room", quick: bool = False) -> dict:
    """{"robot": ..., "collision": ..., "visibility": ..., "headline": {...}, "elapsed": s}."""
    from vistamp_ros.collision.bench import kernel_timings as collision_timings
    from vistamp_ros.robot.bench import kernel_timings as robot_timings
    from vistamp_ros.robot.model import load_robot
    from vistamp_ros.scene.loader import load_scene
    from vistamp_ros.visibility.bench import kernel_timings as visibility_timings

    t0 = time.perf_counter()
    robot, scene = load_robot(robot_name), load_scene(scene_name)
    out: dict = {"robot_name": robot_name, "scene_name": scene_name}
    n = 1000 if quick else None
    out["robot"] = robot_timings(robot, **({"n_batch": n, "n_ik": 50, "repeat": 2} if quick else {}))
    # half the states with the base inside the rooms' footprint, as the collision bench's own CLI does
    inner = (np.asarray(scene.workspace_lo[:2]) / 2.2, np.asarray(scene.workspace_hi[:2]) / 2.2)
    out["collision"] = collision_timings(robot, scene, inner=inner,
                                         **({"n_states": n, "n_edges": 20} if quick else {}))
    out["visibility"] = visibility_timings(scene, fov=robot.fov,
                                           **({"n_segments": 20_000, "n_cones": 200, "min_time": 0.05}
                                              if quick else {}))
    out["headline"] = headline(out)
    out["elapsed"] = time.perf_counter() - t0
    return out


def headline(k: dict) -> dict:
    """The few figures of the summary table."""
    c, v, r = k["collision"], k["visibility"], k["robot"]
    return {
        "collision fast, states/s (batched, 1 core)": 1e6 / c["fast_us_batch"],
        "collision fast, states/s (single calls)": 1e6 / c["fast_us_single"],
        "collision exact, states/s (batched)": 1e6 / c["exact_us_batch"],
        "collision exact, states/s (single calls)": 1e6 / c["exact_us_single"],
        "fast edge check, us/edge": c.get("fast_us_edge", float("nan")),
        "fast tier false-positive rate": c["false_positive_rate"],
        "fast tier misses (must be 0)": c["misses"],
        "occlusion segments/s (serial)": v["segments_per_s_serial"],
        "occlusion segments/s (parallel)": v["segments_per_s_parallel"],
        "visible_fraction calls/s (100 pts)": v["visible_fraction_calls_per_s"],
        "FK batch, us/cfg": r["fk_batch_us_per_cfg"],
        "FK single, us": r["fk_single_us"],
        "arm IK (all solutions), calls/s": r["arm_ik_calls_per_s"],
        "ik_flashlight, ms/call": r["ik_flashlight_ms_per_call"],
    }
