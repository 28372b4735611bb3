"""Every console script of setup.py answers --help with its usage and exit code 0, without starting a node."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
SCRIPTS = re.findall(r'"([\w-]+) = (vistamp_ros[\w.]+):main"', (REPO / "setup.py").read_text())


def test_the_scripts_are_found():
    assert len(SCRIPTS) >= 13 and ("planner_node", "vistamp_ros.ros.planner_node") in SCRIPTS


@pytest.mark.parametrize("name, module", SCRIPTS, ids=[s[0] for s in SCRIPTS])
def test_help(name, module):
    out = subprocess.run([sys.executable, "-c", f"import sys; from {module} import main; sys.exit(main())",
                          "--help"], capture_output=True, text=True, timeout=120, stdin=subprocess.DEVNULL)
    assert out.returncode == 0, out.stdout + out.stderr
    assert "usage:" in out.stdout.lower(), out.stdout
    assert "[INFO]" not in out.stdout + out.stderr, "a node started"
