"""ament_python build of vistamp_ros (also a plain pip package: `pip install -e .`)."""

from glob import glob
import os

from setuptools import find_packages, setup

PACKAGE = "vistamp_ros"


def data_tree(src: str, dest_root: str):
    """(install dir, [files]) pairs for every file below `src`, keeping the layout."""
    out = []
    for root, _dirs, files in os.walk(src):
        if files:
            out.append((os.path.join(dest_root, root), [os.path.join(root, f) for f in files]))
    return out


setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(include=[PACKAGE, f"{PACKAGE}.*"]),
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{PACKAGE}"]),
        (f"share/{PACKAGE}", ["package.xml"]),
        (f"share/{PACKAGE}/launch", glob("launch/*.py")),
        *data_tree("config", f"share/{PACKAGE}"),
    ],
    install_requires=["setuptools"],
    zip_safe=False,
    maintainer="vistamp developers",
    maintainer_email="dev@vistamp.invalid",
    description="Sampling-based visibility task planning for a UR5 with a flashlight (ROS 2 Jazzy).",
    license="BSD-3-Clause",
    tests_require=["pytest"],
    entry_points={
        "console_scripts": [
            "vistamp-render = vistamp_ros.viz.cli:main",
            "vistamp-selftest = vistamp_ros.ros.selftest:main",
            "perception_node = vistamp_ros.ros.perception_node:main",
            "vistamp-make-bag = vistamp_ros.ros.bags.generate:main",
            "vistamp-replay = vistamp_ros.ros.bags.replay:main",
            "vistamp-record = vistamp_ros.ros.bags.record:main",
            "vistamp-bench = vistamp_ros.benchmark.cli:main",
            "planner_node = vistamp_ros.ros.planner_node:main",
            "vistamp-bringup = vistamp_ros.ros.bringup:main",
            "vistamp-call = vistamp_ros.ros.call:main",
            "vistamp-objects = vistamp_ros.ros.objects_cli:main",
            "vistamp-demo = vistamp_ros.ros.demo:main",
            "vistamp-static-tf = vistamp_ros.ros.static_tf:main",
            "vistamp-ur-sim = vistamp_ros.ros.ur_controller_sim:main",
            "vistamp-check-config = vistamp_ros.ros.check_config:main",
        ],
    },
)
