"""What the numbers were measured on: CPU, cores, load, versions, git commit (read-only git queries)."""

from __future__ import annotations

import os
import platform
import subprocess
import sys
import time
from importlib import metadata
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]


def cpu_model() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.lower().startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def _git(*args: str) -> str | None:
    try:
        out = subprocess.run(["git", *args], cwd=REPO, capture_output=True, text=True, timeout=10)
    except (OSError, subprocess.TimeoutExpired):
        return None
    return out.stdout.strip() if out.returncode == 0 else None


def _version(dist: str) -> str | None:
    try:
        return metadata.version(dist)
    except metadata.PackageNotFoundError:
        return None


def machine_info(light: bool = False) -> dict:
    """A JSON-able description of the machine now; ``light`` keeps only time and load."""
    info = {"time": time.strftime("%Y-%m-%dT%H:%M:%S%z"), "loadavg": list(os.getloadavg())}
    if light:
        return info
    import numpy

    status = _git("status", "--porcelain")
    info.update({
        "cpu_model": cpu_model(), "cores": os.cpu_count(),
        "affinity": len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else None,
        "platform": platform.platform(), "python": sys.version.split()[0], "numpy": numpy.__version__,
        "numba": _version("numba"), "ompl": _version("ompl"), "coal": _version("coal"),
        "git_commit": _git("rev-parse", "HEAD"),
        "git_dirty_files": None if status is None else len([ln for ln in status.splitlines() if ln.strip()]),
    })
    return info
