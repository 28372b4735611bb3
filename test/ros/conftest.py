"""Fixtures of the test/ros modules (the harness itself is helpers.py)."""

from __future__ import annotations

import pytest

from ros.helpers import ModuleRos


@pytest.fixture(scope="module")
def ros():
    """A ROS_DOMAIN_ID leased for the test module, and the env for its subprocesses (`helpers.ModuleRos`)."""
    r = ModuleRos()
    yield r
    r.close()
