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


def headline_problem(out: Path) -> str | None:
    """Why results must not be written to ``out`` now, or None: a directory under the repository's docs/results
    (the committed, headline results) from a tree with modified or untracked files, or outside git."""
    results = (REPO / "docs" / "results").resolve()
    target = Path(out).resolve()
    if target != results and results not in target.parents:
        return None
    status = _git("status", "--porcelain")
    if status is None:
        return f"{out}: headline results need a git checkout (the commit goes into run.json); none found at {REPO}"
    dirty = [ln[3:] for ln in status.splitlines() if ln.strip()]
    if dirty:
        shown = ", ".join(dirty[:5]) + (f" and {len(dirty) - 5} more" if len(dirty) > 5 else "")
        return (f"{out}: headline results come from a clean tree of a named commit; {len(dirty)} files are modified "
                f"or untracked ({shown}). Commit them, or pass --allow-dirty (run.json then records them)")
    return None

