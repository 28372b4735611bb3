"""Shared test set-up: ROS 2 stays on this machine, and every run (and every multi-process test) gets its own
ROS_DOMAIN_ID.

At import (before any test imports rclpy) this sets, for the test process and everything it spawns:
ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST, RMW_IMPLEMENTATION (default rmw_fastrtps_cpp), ROS_HOME (default
<repo>/.ros_home) and a ROS_DOMAIN_ID leased with a lock file for the whole session (the one already set is kept
when no other live process holds it).

Fixtures:
- `ros_env`: a `RosEnv(domain_id, env)` with a further domain id leased for one test (never the session's) and
  `env`, a copy of os.environ for subprocesses with that domain and loopback discovery.
- `venv_python`: the interpreter running the tests (the venv's own python: the ROS wheels need its start-up hook).
"""

from __future__ import annotations

import os
import sys
from dataclasses import dataclass
from pathlib import Path

import pytest

from vistamp_ros.ros.selftest import DomainLease, ros_env as _ros_env

REPO_ROOT = Path(__file__).resolve().parent.parent

os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
os.environ.pop("ROS_LOCALHOST_ONLY", None)
os.environ.setdefault("RMW_IMPLEMENTATION", "rmw_fastrtps_cpp")
os.environ.setdefault("ROS_HOME", str(REPO_ROOT / ".ros_home"))
Path(os.environ["ROS_HOME"]).mkdir(parents=True, exist_ok=True)

_prefer = os.environ.get("ROS_DOMAIN_ID", "")
_SESSION_LEASE = DomainLease(prefer=int(_prefer) if _prefer.isdigit() else None)
os.environ["ROS_DOMAIN_ID"] = str(_SESSION_LEASE.domain_id)


@dataclass
class RosEnv:
    domain_id: int
    env: dict


def pytest_report_header(config):
    return (
        f"ROS: ROS_DOMAIN_ID={os.environ['ROS_DOMAIN_ID']} (session lease), "
        f"ROS_AUTOMATIC_DISCOVERY_RANGE={os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE']}, "
        f"RMW_IMPLEMENTATION={os.environ['RMW_IMPLEMENTATION']}"
    )


@pytest.fixture
def ros_env() -> RosEnv:
    lease = DomainLease(exclude=(_SESSION_LEASE.domain_id,))
    try:
        yield RosEnv(domain_id=lease.domain_id, env=_ros_env(lease.domain_id))
    finally:
        lease.release()


@pytest.fixture
def venv_python() -> str:
    return sys.executable
