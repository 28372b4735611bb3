"""package.xml declares every module the package, its launch files and its tests import (scripts/check_dependencies.py)."""

from __future__ import annotations

import importlib.util
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
spec = importlib.util.spec_from_file_location("check_dependencies", ROOT / "scripts" / "check_dependencies.py")
check = importlib.util.module_from_spec(spec)
spec.loader.exec_module(check)


def test_every_import_is_declared_in_package_xml():
    assert check.problems(ROOT) == []


def test_an_undeclared_or_unknown_import_is_reported(tmp_path):
    (tmp_path / "vistamp_ros").mkdir()
    (tmp_path / "launch").mkdir()
    (tmp_path / "test").mkdir()
    (tmp_path / "vistamp_ros" / "a.py").write_text("import numpy\nimport json\nfrom acme_lib import thing\n")
    (tmp_path / "test" / "test_a.py").write_text("import pytest\n")
    (tmp_path / "package.xml").write_text("<package><test_depend>python3-pytest</test_depend></package>")
    assert check.problems(tmp_path) == [
        "acme_lib (imported by vistamp_ros/a.py) has no rosdep key in MODULE_KEYS",
        "numpy (imported by vistamp_ros/a.py) needs <exec_depend>python3-numpy</exec_depend> in package.xml",
    ]
