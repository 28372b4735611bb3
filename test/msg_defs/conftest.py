"""Fixtures of the upstream-definition tests."""

from __future__ import annotations

import hashlib
from pathlib import Path

import pytest


def _git_blob_id(path: Path) -> str:
    data = path.read_bytes()
    return hashlib.sha1(b"blob %d\0" % len(data) + data).hexdigest()


@pytest.fixture
def git_blob_id():
    """``git hash-object`` of a file: equal to ``git rev-parse <tag>:<path>`` upstream when the bytes are."""
    return _git_blob_id
