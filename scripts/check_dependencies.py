#!/usr/bin/env python3
"""Every top-level module that vistamp_ros (the package, its launch files) imports is declared in package.xml.

    python scripts/check_dependencies.py        # exit 0: all declared; 1: the missing ones are printed

Imports are read with ``ast`` (nothing is imported). A module maps to its rosdep key in ``MODULE_KEYS``; the
standard library and the package itself need none. A module missing from the table is an error too, so a new
import cannot slip in without someone deciding its key. Test-only imports (test/) map to test_depend keys.
"""

from __future__ import annotations

import ast
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

# module -> rosdep key (ROS packages by their package name; pip keys where rosdep has only a pip rule)
MODULE_KEYS = {
    "rclpy": "rclpy", "launch": "launch", "launch_ros": "launch_ros", "ament_index_python": "ament_index_python",
    "builtin_interfaces": "builtin_interfaces", "rcl_interfaces": "rcl_interfaces", "std_msgs": "std_msgs",
    "std_srvs": "std_srvs", "geometry_msgs": "geometry_msgs", "sensor_msgs": "sensor_msgs",
    "trajectory_msgs": "trajectory_msgs", "visualization_msgs": "visualization_msgs", "shape_msgs": "shape_msgs",
    "tf2_msgs": "tf2_msgs", "control_msgs": "control_msgs", "zed_msgs": "zed_msgs", "vistamp_msgs": "vistamp_msgs",
    "numpy": "python3-numpy", "scipy": "python3-scipy", "yaml": "python3-yaml", "numba": "python3-numba",
    "matplotlib": "python3-matplotlib", "mpl_toolkits": "python3-matplotlib", "tqdm": "python3-tqdm",
    "coal": "coal", "pinocchio": "pinocchio", "ompl": "ompl",
    "trimesh": "python3-trimesh-pip", "rosbags": "python3-rosbags-pip", "pytransform3d": "python3-pytransform3d-pip",
    "toppra": "python3-toppra-pip",
    # tests
    "pytest": "python3-pytest", "xdist": "python3-pytest-xdist", "hypothesis": "python3-hypothesis",
    "rtree": "python3-rtree", "ur_analytic_ik": "python3-ur-analytic-ik-pip",
}
SELF = {"vistamp_ros", "test", "conftest"}


def imported_modules(files, root: Path = ROOT, own: set[str] = SELF) -> dict[str, set[str]]:
    """{top-level module: files importing it} for absolute imports outside the standard library and the package."""
    out: dict[str, set[str]] = {}
    for path in files:
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                names = [node.module]
            else:
                continue
            for name in names:
                top = name.split(".")[0]
                if top not in sys.stdlib_module_names and top not in own:
                    out.setdefault(top, set()).add(str(path.relative_to(root)))
    return out


def declared(package_xml: Path) -> tuple[set[str], set[str]]:
    """(run-time keys: depend/exec_depend, test keys: test_depend) of a package.xml."""
    root = ET.parse(package_xml).getroot()
    run = {e.text.strip() for tag in ("depend", "exec_depend") for e in root.iter(tag)}
    return run, {e.text.strip() for e in root.iter("test_depend")}


def problems(root: Path = ROOT) -> list[str]:
    run, test = declared(root / "package.xml")
    own = SELF | {p.name for p in (root / "test").iterdir() if (p / "__init__.py").is_file()}  # test/ros, ...
    found = []
    package_files = sorted((root / "vistamp_ros").rglob("*.py")) + sorted((root / "launch").glob("*.py"))
    groups = ((package_files, run, "exec_depend"),
              (sorted((root / "test").rglob("*.py")), run | test, "test_depend"))
    for files, keys, tag in groups:
        for module, users in sorted(imported_modules(files, root, own).items()):
            key = MODULE_KEYS.get(module)
            if key is None:
                found.append(f"{module} (imported by {sorted(users)[0]}) has no rosdep key in MODULE_KEYS")
            elif key not in keys:
                found.append(f"{module} (imported by {sorted(users)[0]}) needs <{tag}>{key}</{tag}> in package.xml")
    return found


def main() -> int:
    found = problems()
    for line in found:
        print(line)
    return int(bool(found))


if __name__ == "__main__":
    sys.exit(main())
