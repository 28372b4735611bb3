"""Success rate and cost of the numeric IK fallback (robot/numeric_ik.py) for a 6-joint arm no UR chain fits: a
UR5e whose elbow axis is turned 0.4 rad (the test arm of test_ur_models.py), 100 random reachable tool0 poses, for
several seed-table sizes, seeds per pose and step caps.

    .venv/bin/python scripts/measure_numeric_ik.py   # -> a markdown table on stdout (docs/results/numeric_ik/)
"""

from __future__ import annotations

import re
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from vistamp_ros.paths import config_dir
from vistamp_ros.robot import numeric_ik as N
from vistamp_ros.robot.model import load_robot
from vistamp_ros.robot.ur_dh import arm_frames

SETTINGS = [(8192, 8, 0.05), (8192, 16, 0.05), (8192, 8, 0.15), (32768, 8, 0.1), (32768, 16, 0.1)]


def bent_ur5e(tmp: Path):
    vendored = config_dir() / "robots" / "ur_description"
    text = (vendored / "urdf" / "ur5e.urdf").read_text()
    bent = re.sub(r'(<joint name="elbow_joint" type="revolute">(?:(?!</joint>).)*?<origin rpy=")0 0 0(")',
                  r"\g<1>0.4 0 0\2", text, flags=re.S)
    (tmp / "bent.urdf").write_text(bent)
    robot_file = (config_dir() / "robots" / "ur3e_fixed.yaml").read_text()
    (tmp / "bent.yaml").write_text(robot_file.replace("urdf: ur_description/urdf/ur3e.urdf", f"urdf: {tmp / 'bent.urdf'}")
                                   .replace("ur_description/config/ur3e", str(vendored / "config" / "ur5e")))
    return load_robot(tmp / "bent.yaml")


def main() -> int:
    with tempfile.TemporaryDirectory() as tmp:
        robot = bent_ur5e(Path(tmp))
        Q = np.random.default_rng(5).uniform(-np.pi, np.pi, (100, 6))
        T = arm_frames(robot, Q)[:, -1]
        print(f"arm: {robot.urdf_path.name}; UR DH fit residual {robot.ur_dh.residual_m:.3f} m; 100 poses\n")
        print("| seeds | per pose | max step (rad) | poses solved | solutions | ms per pose |")
        print("|---|---|---|---|---|---|")
        for n_seeds, per_pose, max_step in SETTINGS:
            N.N_SEEDS, N.SEEDS_PER_POSE, N.NUMERIC_MAX_STEP = n_seeds, per_pose, max_step
            ik = N.NumericIK.build(robot)
            t = time.perf_counter()
            rows, pose = ik.solve(robot, T)
            ms = (time.perf_counter() - t) / len(T) * 1e3
            print(f"| {n_seeds} | {per_pose} | {max_step} | {len(np.unique(pose))} | {len(rows)} | {ms:.2f} |")
        print("\n| arm | IK | ms per ik_flashlight call (32 bases x 8 rolls) | solutions per call |")
        print("|---|---|---|---|")
        calibrated = Path(tmp) / "ur10e_calibrated.urdf"
        calibrated.write_text(perturbed_ur10e())
        for label, arm in [("UR10e (ur10e_mobile)", load_robot("ur10e_mobile")),
                           ("UR10e, joint origins moved <= 2 mm / 2 mrad", load_robot("ur10e_mobile", urdf=calibrated)),
                           ("UR5e, elbow axis turned 0.4 rad (fixed)", robot)]:
            kind = "numeric" if arm.numeric_ik is not None else ("closed form" if arm.ur_dh.exact else "refined")
            ms, n = ik_flashlight_cost(arm)
            print(f"| {label} | {kind} | {ms:.1f} | {n:.0f} |")
    return 0


def perturbed_ur10e() -> str:
    """ur10e.urdf with each arm joint's origin moved by up to 2 mm and 2 mrad per coordinate (as a calibration)."""
    rng = np.random.default_rng(7)
    text = (config_dir() / "robots" / "ur_description" / "urdf" / "ur10e.urdf").read_text()

    def move(m):
        rpy = np.array(m.group(2).split(), dtype=float) + rng.uniform(-0.002, 0.002, 3)
        xyz = np.array(m.group(3).split(), dtype=float) + rng.uniform(-0.002, 0.002, 3)
        return f'{m.group(1)}<origin rpy="{" ".join(f"{v:.17g}" for v in rpy)}" xyz="{" ".join(f"{v:.17g}" for v in xyz)}"/>'
    return re.sub(r'(<joint name="(?:shoulder|elbow|wrist)[^"]*" type="revolute">(?:(?!</joint>).)*?)'
                  r'<origin rpy="([^"]*)" xyz="([^"]*)"/>', move, text, flags=re.S)


def ik_flashlight_cost(robot, calls: int = 200) -> tuple[float, float]:
    from vistamp_ros.robot.ik import ik_flashlight

    rng = np.random.default_rng(0)
    centre = robot.mount[:3, 3] + np.array([0.5, 0.2, 0.4])
    ik_flashlight(robot, centre, np.array([1.0, 0.0, -0.2]), rng)  # compiled kernels warm
    t, n = time.perf_counter(), 0
    for _ in range(calls):
        n += len(ik_flashlight(robot, centre + rng.uniform(-0.3, 0.3, 3), rng.normal(size=3), rng, variants="one"))
    return (time.perf_counter() - t) / calls * 1e3, n / calls


if __name__ == "__main__":
    sys.exit(main())
