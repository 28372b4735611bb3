"""Vendor every UR arm of Universal Robots' ur_description: its URDF as xacro expands it, its collision meshes and
its joint limits, into ``config/robots/ur_description/``.

Run once per upstream release (the outputs are committed; nothing here runs at install or test time):

    git -C <Universal_Robots_ROS2_Description clone> archive 2.4.5 | tar -x -C /tmp/urd/share/ur_description
    python scripts/generate_ur_descriptions.py /tmp/urd/share/ur_description --xacro <path to xacro>

``xacro`` is the PyPI distribution of ROS xacro. It resolves ``$(find ur_description)`` through
``ament_index_python``; without a ROS install the script puts a one-function stand-in for that module on
xacro's path that answers with the given directory. Each URDF is ``ur.urdf.xacro ur_type:=<model> name:=<model>``
with the defaults of that release, i.e. exactly what ``robot_state_publisher`` publishes for an uncalibrated arm.
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

MODELS = ("ur3", "ur3e", "ur5", "ur5e", "ur10", "ur10e", "ur16e", "ur20", "ur30")
STAND_IN = """import os
def get_package_share_directory(package):
    return os.path.join(os.environ["VISTAMP_UR_SHARE"], package)
"""


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("ur_description", type=Path, help="an extracted ur_description release (its share dir)")
    parser.add_argument("--xacro", default="xacro", help="the xacro executable")
    parser.add_argument("--out", type=Path, default=Path(__file__).resolve().parents[1] / "config/robots/ur_description")
    args = parser.parse_args(argv)
    src = args.ur_description.resolve()
    if src.name != "ur_description" or not (src / "urdf/ur.urdf.xacro").is_file():
        parser.error(f"{src} is not an extracted ur_description (a directory of that name with urdf/ur.urdf.xacro)")
    with tempfile.TemporaryDirectory() as shim:
        (Path(shim) / "ament_index_python").mkdir()
        (Path(shim) / "ament_index_python/__init__.py").write_text("")
        (Path(shim) / "ament_index_python/packages.py").write_text(STAND_IN)
        env = dict(os.environ, VISTAMP_UR_SHARE=str(src.parent),
                   PYTHONPATH=os.pathsep.join(filter(None, [shim, os.environ.get("PYTHONPATH")])))
        for model in MODELS:
            urdf = subprocess.run([args.xacro, str(src / "urdf/ur.urdf.xacro"), f"ur_type:={model}", f"name:={model}"],
                                  env=env, check=True, capture_output=True, text=True).stdout
            (args.out / "urdf").mkdir(parents=True, exist_ok=True)
            (args.out / "urdf" / f"{model}.urdf").write_text(urdf)
            for name in ("joint_limits.yaml", "default_kinematics.yaml"):
                (args.out / "config" / model).mkdir(parents=True, exist_ok=True)
                shutil.copyfile(src / "config" / model / name, args.out / "config" / model / name)
            meshes = src / "meshes" / model / "collision"
            if meshes.is_dir():
                shutil.copytree(meshes, args.out / "meshes" / model / "collision", dirs_exist_ok=True)
            print(f"{model}: {len(urdf)} bytes of URDF", file=sys.stderr)
    for licence in src.glob("meshes/*/LICENSE*"):
        shutil.copyfile(licence, args.out / "meshes" / licence.parent.name / licence.name)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
