"""Cache files (cache_io.py): stable keys, atomic writes, loads that refuse another kind, version or key."""

from __future__ import annotations

import os

import numpy as np
import pytest

from vistamp_ros.planning.cache_io import (CorruptCacheError, StaleCacheError, cache_key, load_npz_checked,
                                           save_npz_atomic)


def _arrays(key="k1", kind="thing", version=1):
    return dict(kind=np.str_(kind), format_version=np.int64(version), key=np.str_(key), data=np.arange(5.0))


def test_round_trip_and_no_temp_files(tmp_path):
    path = tmp_path / "sub" / "c.npz"
    save_npz_atomic(path, _arrays())
    assert sorted(os.listdir(path.parent)) == ["c.npz"]
    got = load_npz_checked(path, "k1", "thing", 1)
    np.testing.assert_array_equal(got["data"], np.arange(5.0))


def test_another_key_kind_or_version_is_refused(tmp_path):
    path = tmp_path / "c.npz"
    save_npz_atomic(path, _arrays())
    with pytest.raises(StaleCacheError, match="key"):
        load_npz_checked(path, "k2", "thing", 1)
    with pytest.raises(StaleCacheError, match="format version"):
        load_npz_checked(path, "k1", "thing", 2)
    with pytest.raises(CorruptCacheError, match="expected a 'other'"):
        load_npz_checked(path, "k1", "other", 1)
    path.write_bytes(path.read_bytes()[:-30])
    with pytest.raises(CorruptCacheError, match="unreadable"):
        load_npz_checked(path, "k1", "thing", 1)
    save_npz_atomic(path, {"data": np.zeros(2)})
    with pytest.raises(CorruptCacheError, match="missing 'kind'"):
        load_npz_checked(path, "k1", "thing", 1)


def test_keys_are_stable_and_depend_on_every_part():
    assert cache_key("a", {"x": 1, "y": 2}) == cache_key("a", {"y": 2, "x": 1})
    assert cache_key("a", 1) != cache_key("a", 2) and cache_key("a") != cache_key("b")
    assert len(cache_key("a")) == 24
