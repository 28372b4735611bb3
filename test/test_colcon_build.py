"""The repository builds the way a full ROS 2 Jazzy user builds it: `colcon build` of both packages (vistamp_msgs,
ament_cmake; vistamp_ros, ament_python) in a scratch workspace, then the install space, once sourced, provides
the service type and the package (imported from install/, not from the venv)."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import sysconfig
from pathlib import Path

import pytest

pytestmark = pytest.mark.slow

REPO = Path(__file__).resolve().parent.parent
VENV = Path(sys.prefix)
IGNORE = shutil.ignore_patterns("__pycache__", "*.pyc", "build", "install", "log", "*.egg-info", ".pytest_cache")


def _workspace(tmp_path: Path) -> Path:
    src = tmp_path / "ws" / "src"
    pkg = src / "vistamp_ros"
    pkg.mkdir(parents=True)
    for name in ("package.xml", "setup.py", "setup.cfg"):
        shutil.copy2(REPO / name, pkg / name)
    for name in ("resource", "vistamp_ros", "config", "launch"):
        if (REPO / name).is_dir():
            shutil.copytree(REPO / name, pkg / name, ignore=IGNORE)
    shutil.copytree(REPO / "msg_defs", src / "msg_defs", ignore=IGNORE)
    return src.parent


def _env() -> dict:
    """The venv's tools first on PATH, the venv prefix for CMake/ament, and the ROS wheels' library path set
    explicitly (in a fixed order) so the install space's libraries, prepended by setup.*, win deterministically."""
    env = {k: v for k, v in os.environ.items() if not k.startswith(("COLCON", "AMENT_", "CMAKE_PREFIX"))}
    env["PATH"] = f"{VENV / 'bin'}{os.pathsep}{env.get('PATH', '')}"
    env["AMENT_PREFIX_PATH"] = str(VENV)
    env["CMAKE_PREFIX_PATH"] = str(VENV)
    site = Path(sysconfig.get_paths()["purelib"])
    env["LD_LIBRARY_PATH"] = os.pathsep.join([str(VENV / "lib"), *sorted(str(p) for p in site.glob("ros_*.libs"))])
    env["_ROS_WHEELS_BOOTSTRAP_COMPLETE"] = "1"
    env.pop("PYTHONPATH", None)
    return env


CHECK = r"""
import os, sys
from vistamp_msgs.srv import PlanToIlluminate
import vistamp_msgs, vistamp_ros
from rclpy.serialization import serialize_message, deserialize_message
from vistamp_ros.paths import config_dir
req = PlanToIlluminate.Request(planner="fov_prm")
req.target.radius = 0.1
assert deserialize_message(serialize_message(req), PlanToIlluminate.Request) == req
libs = sorted({l.split()[-1] for l in open("/proc/self/maps") if "vistamp_msgs" in l and ".so" in l})
print("vistamp_msgs", vistamp_msgs.__file__)
print("vistamp_ros", vistamp_ros.__file__)
print("config", config_dir())
for lib in libs:
    print("lib", lib)
print("SUCCESS", PlanToIlluminate.Response.SUCCESS)
"""


def test_colcon_build_and_import_from_install_space(tmp_path):
    ws = _workspace(tmp_path)
    env = _env()
    build = subprocess.run(
        [str(VENV / "bin" / "colcon"), "--log-base", "log", "build", "--event-handlers", "console_direct-",
         "--cmake-args", "-DBUILD_TESTING=OFF"],
        cwd=ws, env=env, stdin=subprocess.DEVNULL, capture_output=True, text=True, timeout=900,
    )
    assert build.returncode == 0, f"colcon build failed:\n{build.stdout[-6000:]}\n{build.stderr[-6000:]}"
    install = ws / "install"
    assert (install / "vistamp_msgs" / "share" / "vistamp_msgs" / "srv" / "PlanToIlluminate.srv").is_file()
    assert (install / "vistamp_ros" / "share" / "vistamp_ros" / "package.xml").is_file()

    # colcon-bash writes setup.bash (what ROS users source); colcon-core alone writes the POSIX setup.sh.
    setup = "install/setup.bash" if (install / "setup.bash").is_file() else "install/setup.sh"
    (ws / "check.py").write_text(CHECK)
    run = subprocess.run(
        ["bash", "-c", f"source {setup} && python check.py"],
        cwd=ws, env=env, stdin=subprocess.DEVNULL, capture_output=True, text=True, timeout=120,
    )
    assert run.returncode == 0, f"import from the install space failed ({setup}):\n{run.stdout}\n{run.stderr}"
    lines = run.stdout.splitlines()
    info = dict(line.split(" ", 1) for line in lines if " " in line and not line.startswith("lib "))
    libs = [line[4:] for line in lines if line.startswith("lib ")]
    inst = str(install.resolve()) + os.sep
    assert info["vistamp_msgs"].startswith(inst), info
    assert info["vistamp_ros"].startswith(inst), info
    assert info["config"].startswith(inst), info
    assert info["SUCCESS"] == "1"
    assert libs, "no vistamp_msgs library was loaded"
    assert all(lib.startswith(inst) for lib in libs), f"libraries not from the install space: {libs}"
