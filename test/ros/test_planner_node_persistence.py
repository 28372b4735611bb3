"""planner_node persistence across restarts: save on SIGTERM, autosave, reload (same roadmap node count), and a
truncated roadmap file detected, logged and rebuilt while the node keeps serving."""

from __future__ import annotations

import re
import signal
from pathlib import Path

import numpy as np
import pytest

from ros import helpers as H


pytestmark = pytest.mark.ros


# A free ball of r 0.7 m: the 30 deg beam holds all of it only from >= 0.7 / sin 15 deg = 2.7 m, where its far side
# is beyond the 3 m range, so alpha = 1 is impossible; not one of the proofs planning/feasibility.py makes (those
# would answer at once), so a planner searches until its limit.
UNSEEABLE = (3.6, 1.3, 1.25)


def _params(cache: Path, autosave: float) -> dict:
    return {"scene": "double_room", "robot": "ur5_mobile", "cache_dir": str(cache), "autosave_period": autosave,
            "prebuild": False, "default_planner": "prm"}


def _probe(peer):
    """A request rejected before planning: its answer still carries the prm roadmap's statistics."""
    from vistamp_ros.planning.status import Status

    resp = peer.call(H.make_request(radius=0.0, start=H.START, planner="prm"))
    assert resp.result_code == Status.INVALID_TARGET, resp.message
    return resp


def _plan(peer, seed: int):
    from vistamp_ros.planning.status import Status

    resp = peer.call(H.make_request(start=H.START, planner="prm", seed=seed, time_limit=60.0), timeout=120.0)
    assert resp.result_code == Status.SUCCESS, resp.message
    return resp


def test_restart_reloads_roadmap_and_rebuilds_a_truncated_one(ros, tmp_path):
    cache = tmp_path / "cache"
    roadmap = cache / "roadmap_prm.npz"

    # 1. plan, SIGTERM: the roadmap is saved on shutdown (autosave off)
    proc, peer = H.start_and_connect(ros, tmp_path / "run1.log", _params(cache, 0.0), "test_persist_1")
    try:
        assert _probe(peer).roadmap_nodes == 0
        n1 = _plan(peer, seed=1).roadmap_nodes
        assert n1 > 0
        assert not roadmap.exists()  # nothing written before shutdown
    finally:
        peer.close()
        rc = proc.terminate(signal.SIGTERM)
    out = proc.output()
    assert rc == 0, out
    assert re.search(rf"saved 1 cache file\(s\) to .*\(shutdown; prm {n1} nodes", out), out
    assert roadmap.is_file()

    # 2. restart: loaded with the same node count, plans again, autosave writes the grown roadmap
    proc, peer = H.start_and_connect(ros, tmp_path / "run2.log", _params(cache, 1.0), "test_persist_2")
    try:
        assert f"loaded prm roadmap ({n1} nodes)" in proc.output(), proc.output()
        assert _probe(peer).roadmap_nodes == n1
        resp = _plan(peer, seed=2)
        n2 = resp.roadmap_nodes
        assert n2 >= n1
        assert H.wait_until(lambda: f"(autosave; prm {n2} nodes" in proc.output(), 20.0), proc.output()
    finally:
        peer.close()
        rc = proc.terminate(signal.SIGINT)
    assert rc == 0, proc.output()

    # 3. a truncated file: detected and logged at start, the node serves from an empty roadmap; a SIGTERM while it
    #    plans waits for that plan and saves the result
    data = roadmap.read_bytes()
    roadmap.write_bytes(data[: len(data) // 2])
    proc, peer = H.start_and_connect(ros, tmp_path / "run3.log", _params(cache, 0.0), "test_persist_3")
    try:
        out = proc.output()
        assert "discarded prm roadmap cache" in out and str(roadmap) in out, out
        assert "WARN" in out.split("discarded prm roadmap cache")[0].rsplit("\n", 1)[-1]
        assert _probe(peer).roadmap_nodes == 0
        # no state sees all of UNSEEABLE: with alpha = 1 prm searches its whole budget
        in_flight = peer.call_async(H.make_request(center=UNSEEABLE, radius=0.7, start=H.START, planner="prm",
                                                   min_visible_fraction=1.0, seed=3, time_limit=30.0))
        assert H.wait_until(lambda: "request 2: prm" in proc.output(), 30.0), proc.output()
    finally:
        rc = proc.terminate(signal.SIGTERM, timeout=120.0)
        answered = H.wait_until(in_flight.done, 5.0)
        peer.close()
    out = proc.output()
    assert rc == 0, out
    # its client got the answer before the node went away
    from vistamp_ros.planning.status import Status

    assert answered, out
    assert in_flight.result().result_code == Status.PREEMPTED and in_flight.result().error_source == "cancel"
    # the request in flight is abandoned (answered PREEMPTED), then what it grew is saved
    assert "signal SIGTERM: abandoning the request in flight" in out, out
    assert out.index("signal SIGTERM") < out.index("request 2: PREEMPTED") < out.index("(shutdown; prm"), out
    m = re.search(r"saved 1 cache file\(s\) to .*\(shutdown; prm (\d+) nodes", out)
    assert m, out
    n3 = int(m.group(1))
    assert n3 > 0
    with np.load(roadmap, allow_pickle=False) as npz:  # a complete, readable file again
        assert str(npz["kind"]) == "roadmap"

    # 4. and that file is reloaded as it was saved
    proc, peer = H.start_and_connect(ros, tmp_path / "run4.log", _params(cache, 0.0), "test_persist_4")
    try:
        assert f"loaded prm roadmap ({n3} nodes)" in proc.output(), proc.output()
        assert _probe(peer).roadmap_nodes == n3
    finally:
        peer.close()
        assert proc.terminate() == 0


def test_a_second_signal_stops_at_once_and_says_whether_the_caches_were_saved(ros, tmp_path):
    """SIGTERM twice in a row while a request plans: the client still gets an answer, the node is gone within
    seconds, and its exit code tells whether the caches were saved (0 and "saved", or 1 and "NOT saved")."""
    import time

    from vistamp_ros.planning.status import Status

    proc, peer = H.start_and_connect(ros, tmp_path / "run.log", _params(tmp_path / "cache", 0.0), "test_signal_2")
    try:
        in_flight = peer.call_async(H.make_request(center=UNSEEABLE, radius=0.7, start=H.START, planner="prm",
                                                   min_visible_fraction=1.0, seed=3, time_limit=60.0))
        assert H.wait_until(lambda: "request 1: prm" in proc.output(), 30.0), proc.output()
        proc.proc.send_signal(signal.SIGTERM)
        time.sleep(0.05)
        t0 = time.monotonic()
        rc = proc.terminate(signal.SIGTERM, timeout=30.0)
        stopped_after = time.monotonic() - t0
        answered = H.wait_until(in_flight.done, 5.0)
    finally:
        peer.close()
        proc.kill()
    out = proc.output()
    assert stopped_after < 20.0, out
    assert "Traceback" not in out and "InvalidHandle" not in out, out
    if rc == 0:
        assert "saved 1 cache file(s)" in out and "caches NOT saved" not in out, out
    else:
        assert rc == 1 and "caches NOT saved" in out, out
    if answered:  # a second signal may cut the wait for the answer short; when it came, it is PREEMPTED
        assert in_flight.result().result_code == Status.PREEMPTED, in_flight.result().message
    else:
        assert "the request in flight was not answered" in out, out


def test_bad_robot_or_scene_file_is_fatal_with_exit_code_2(ros, tmp_path):
    from vistamp_ros.paths import config_dir

    bad = tmp_path / "broken_scene.yaml"
    bad.write_text("name: broken\nworkspace: {lo: [0, 0, 0]}\nboxes: [{name: b, lo: [1, 1, 1]}]\n")
    robot_text = (config_dir() / "robots" / "ur5_fixed.yaml").read_text()
    assert "acceleration_limit: 3.14 " in robot_text
    bad_robot = tmp_path / "broken_robot.yaml"
    bad_robot.write_text(robot_text.replace("acceleration_limit: 3.14 ", "acceleration_limit: fast "))
    for params, fragment in ((dict(scene=str(bad)), "cannot load scene"),
                             (dict(scene="ur5_cell", robot=str(bad_robot)), "arm.acceleration_limit"),
                             (dict(scene="ur5_cell", robot=str(tmp_path / "missing_robot.yaml")),
                              "robot file not found"),
                             (dict(scene="ur5_cell", velocity_scale=1.5), "velocity_scale")):
        proc = H.PlannerProcess(ros.env, tmp_path / "bad.log", {**params, "cache_dir": str(tmp_path / "c")})
        try:
            rc = proc.proc.wait(timeout=60)
        finally:
            proc.kill()
        out = proc.output()
        assert rc == 2, out
        assert "FATAL" in out and fragment in out, out


def test_a_cache_dir_in_use_is_refused_and_unfinished_saves_are_removed(ros, tmp_path):
    """Two nodes on one cache_dir would overwrite each other's roadmaps: the second one does not start. The first
    one, starting, removes the .tmp-*.npz a killed save left."""
    import os

    from vistamp_ros.planning.cache_io import CacheDirLock

    cache = tmp_path / "cache"
    held = CacheDirLock(cache)  # this test process is "the other node"
    try:
        proc = H.PlannerProcess(ros.env, tmp_path / "second.log", {"scene": "ur5_cell", "cache_dir": str(cache)})
        try:
            rc = proc.proc.wait(timeout=60)
        finally:
            proc.kill()
        out = proc.output()
        assert rc == 2 and "FATAL" in out and f"in use by another process (pid {os.getpid()})" in out, out
    finally:
        held.release()
    (cache / ".tmp-abc123.npz").write_bytes(b"half a save")
    proc, peer = H.start_and_connect(ros, tmp_path / "first.log", _params(cache, 0.0), "test_cache_lock")
    try:
        assert not (cache / ".tmp-abc123.npz").exists()
        assert "removed 1 unfinished cache file(s)" in proc.output()
    finally:
        peer.close()
        assert proc.terminate() == 0, proc.output()
