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


def _crafted(path, **changes):
    """Rewrite the npz at ``path`` with some arrays replaced (a valid file with the right key, as an attacker or a
    broken disk could leave it)."""
    with np.load(path, allow_pickle=False) as f:
        arrays = {k: f[k] for k in f.files}
    for name, edit in changes.items():
        arrays[name] = edit(arrays[name].copy())
    np.savez(path, **arrays)


def _nan_first(a):
    a.reshape(-1)[0] = np.nan
    return a


def _negative_first(a):
    a[0] = -1.0
    return a


def _beyond_limits(a):
    a[0, 0] = 1e3
    return a


@pytest.mark.parametrize("name, edit, reason", [
    ("q", _nan_first, "non-finite nodes"),
    ("ew", _negative_first, "edge weights"),
    ("q", _beyond_limits, "outside the robot's joint limits"),
])
def test_a_crafted_roadmap_is_discarded_not_crashed_on_nor_reused(tmp_path, name, edit, reason):
    from vistamp_ros.planning.roadmap_search import grow
    from vistamp_ros.planning.session import PlanningSession
    from vistamp_ros.robot.model import load_robot
    from vistamp_ros.scene.loader import load_scene

    from .conftest import make_query

    scene = load_scene("tiny")
    robot = load_robot(scene.default_robot)
    session = PlanningSession(robot, scene, cache_dir=tmp_path)
    roadmap = session.roadmap("fov_prm")
    grower = make_query(session.world, start=robot.clamp(np.zeros(robot.dof)), seed=1)
    while roadmap.n_edges == 0:
        grow(grower, roadmap, session.options.fov_prm.roadmap)
    session.save()
    _crafted(tmp_path / "roadmap_fov_prm.npz", **{name: edit})
    again = PlanningSession(robot, scene, cache_dir=tmp_path)
    assert again.roadmap("fov_prm").n_nodes == 0
    assert any(e.startswith("discarded fov_prm roadmap cache") and reason in e for e in again.events), again.events


def test_a_vi_tree_with_nan_boxes_is_discarded_and_rebuilt(tmp_path):
    from vistamp_ros.planning.algorithms.vi_tree import VITreeOptions
    from vistamp_ros.planning.session import PlanningSession, SessionOptions
    from vistamp_ros.robot.model import load_robot
    from vistamp_ros.scene.loader import load_scene

    scene = load_scene("tiny")
    robot = load_robot(scene.default_robot)
    options = SessionOptions(vi_tree=VITreeOptions(n_samples=200, min_side=0.4))
    built = PlanningSession(robot, scene, cache_dir=tmp_path, options=options)
    built.vi_tree()
    built.save()
    _crafted(tmp_path / "vi_tree.npz", boxes=_nan_first)
    again = PlanningSession(robot, scene, cache_dir=tmp_path, options=options)
    tree = again.vi_tree()
    assert np.all(np.isfinite(tree.boxes))
    assert any("discarded VI-tree cache" in e and "not finite" in e for e in again.events), again.events


def test_cache_dir_lock_is_exclusive_and_clears_unfinished_saves(tmp_path):
    import os

    import pytest

    from vistamp_ros.planning.cache_io import CacheDirBusy, CacheDirLock

    (tmp_path / ".tmp-x1.npz").write_bytes(b"partial")
    (tmp_path / "roadmap_fov_prm.npz").write_bytes(b"kept")
    first = CacheDirLock(tmp_path)
    assert first.removed == [".tmp-x1.npz"] and (tmp_path / "roadmap_fov_prm.npz").exists()
    with pytest.raises(CacheDirBusy, match=f"pid {os.getpid()}"):
        CacheDirLock(tmp_path)
    first.release()
    CacheDirLock(tmp_path).release()  # free again once released


def test_a_directory_in_a_cache_files_place_is_moved_aside_once_and_saves_succeed(tmp_path):
    from vistamp_ros.planning.session import PlanningSession
    from vistamp_ros.robot.model import load_robot
    from vistamp_ros.scene.loader import load_scene

    (tmp_path / "roadmap_fov_prm.npz").mkdir()
    (tmp_path / "roadmap_fov_prm.npz" / "someones_file").write_text("kept")
    scene = load_scene("tiny")
    session = PlanningSession(load_robot(scene.default_robot), scene, cache_dir=tmp_path)
    session.roadmap("fov_prm")
    session.save()
    aside = tmp_path / "roadmap_fov_prm.npz.not-a-cache-1"
    assert (aside / "someones_file").read_text() == "kept"  # nothing deleted
    assert (tmp_path / "roadmap_fov_prm.npz").is_file()
    assert [e for e in session.events if "not a file" in e] == [
        f"{tmp_path / 'roadmap_fov_prm.npz'} was not a file (a directory?): moved aside to {aside}, cache saved"]
    session.save()  # the next save finds a file there: nothing more to report
    assert len([e for e in session.events if "not a file" in e]) == 1
    from vistamp_ros.planning.roadmap import Roadmap

    assert Roadmap.load(tmp_path / "roadmap_fov_prm.npz", session.roadmap("fov_prm").key).n_nodes == 0
