"""Bag tools: the generator (deterministic, small, what it promises), and replay -> record across processes over DDS."""

from __future__ import annotations

import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest
from rosbags.interfaces import MessageDefinitionFormat
from rosbags.rosbag2 import Reader

from vistamp_ros.geometry.enclosing_sphere import minimum_enclosing_sphere
from vistamp_ros.ros.bags import generate as gen
from vistamp_ros.ros.bags.types import make_typestore
from vistamp_ros.ros.perception import (
    TRACKING_OK,
    TRACKING_SEARCHING,
    TRACKING_TERMINATE,
    object_corners,
    target_sphere_from_objects,
)

FIXTURES = Path(__file__).resolve().parent.parent / "fixtures" / "bags"
FIXTURE_ARGS = {
    "table_s1": dict(seed=1, placement="table"),
    "shelf2_s2": dict(seed=2, placement="shelf_2"),
    "shelf3_s3": dict(seed=3, placement="shelf_3"),
    "malformed_s4": dict(seed=4, placement="table", malformed=True),
}
DISCOVERY = 15.0


def read_messages(bag) -> dict[str, list[tuple[int, bytes]]]:
    out: dict[str, list[tuple[int, bytes]]] = {}
    with Reader(Path(bag)) as reader:
        for conn, t, raw in reader.messages():
            out.setdefault(conn.topic, []).append((t, bytes(raw)))
    return out


def decoded(bag, topic):
    store = make_typestore()
    with Reader(Path(bag)) as reader:
        conns = [c for c in reader.connections if c.topic == topic]
        return [store.deserialize_cdr(raw, c.msgtype) for c, _t, raw in reader.messages(conns)]


# ---------------------------------------------------------------------------------------------------------------
# generator


def test_same_seed_same_bytes_other_seed_other_bag(tmp_path):
    a = gen.generate_bag(tmp_path / "a", seed=5, duration=2.0)
    b = gen.generate_bag(tmp_path / "b", seed=5, duration=2.0)
    c = gen.generate_bag(tmp_path / "c", seed=6, duration=2.0)
    assert read_messages(tmp_path / "a") == read_messages(tmp_path / "b")
    assert a == b
    assert read_messages(tmp_path / "a") != read_messages(tmp_path / "c")
    assert a["target_sphere"] != c["target_sphere"]
    with pytest.raises(gen.GenerateError, match="exists"):
        gen.generate_bag(tmp_path / "a", seed=5)
    gen.generate_bag(tmp_path / "a", seed=6, duration=2.0, force=True)
    assert read_messages(tmp_path / "a") == read_messages(tmp_path / "c")


@pytest.mark.parametrize("name", sorted(FIXTURE_ARGS))
def test_fixtures_are_small_and_match_the_generator(name, tmp_path):
    bag = FIXTURES / name
    size = sum(f.stat().st_size for f in bag.iterdir())
    assert size < 1_000_000, f"{name} is {size} bytes"
    regenerated = gen.generate_bag(tmp_path / name, **FIXTURE_ARGS[name])
    assert read_messages(tmp_path / name) == read_messages(bag), (
        f"fixture {name} is stale: regenerate it as test/fixtures/bags/README.md says"
    )
    stored = gen.load_ground_truth(bag)
    sphere, stored_sphere = regenerated.pop("target_sphere"), stored.pop("target_sphere")
    assert regenerated == stored
    np.testing.assert_allclose(sphere["center"], stored_sphere["center"], rtol=0, atol=1e-12)
    assert sphere["radius"] == pytest.approx(stored_sphere["radius"], abs=1e-12)


@pytest.mark.parametrize("name", ["table_s1", "shelf2_s2", "shelf3_s3"])
def test_bag_content_is_what_the_generator_promises(name):
    bag = FIXTURES / name
    gt = gen.load_ground_truth(bag)
    from vistamp_ros.scene.loader import load_scene

    scene = load_scene("ur5_cell")
    region = scene.target_regions[gt["region"]]
    assert region.group == FIXTURE_ARGS[name]["placement"]
    # true objects stand on the region's floor, inside it; the truth sphere is the MES of their true corners
    all_corners = []
    for obj in gt["objects"]:
        corners = np.array(obj["corners"])
        all_corners.append(corners)
        assert corners[:, 2].min() == pytest.approx(region.lo[2])
        assert np.all(corners[:, :2] >= region.lo[:2] - 1e-9) and np.all(corners[:, :2] <= region.hi[:2] + 1e-9)
        dims = sorted(obj["dimensions_whl"])
        assert 0.06 < dims[0] and dims[-1] < 0.12
    truth = minimum_enclosing_sphere(np.concatenate(all_corners))
    np.testing.assert_allclose(gt["target_sphere"]["center"], truth.center, atol=1e-12)
    assert gt["target_sphere"]["radius"] == pytest.approx(truth.radius, abs=1e-12)

    msgs = decoded(bag, gen.OBJECTS_TOPIC)
    stamps = np.array([m.header.stamp.sec + m.header.stamp.nanosec * 1e-9 for m in msgs])
    gaps = np.diff(stamps) * gen.DETECTION_RATE
    assert np.all(gaps > 0.5)
    assert np.sum(np.round(gaps) == 2) >= 1, "no dropped frame"
    assert all(m.header.frame_id == "world" for m in msgs)
    objs = [o for m in msgs for o in m.objects]
    states = {o.tracking_state for o in objs}
    assert {TRACKING_OK, TRACKING_SEARCHING, TRACKING_TERMINATE} <= states
    assert any(len(m.objects) == 1 for m in msgs), "the lost track never disappears"
    assert len({o.label_id for o in objs if o.label == "pen_holder"}) == 2, "the lost track comes back with a new id"
    conf = np.array([o.confidence for o in objs])
    assert conf.min() >= 40 and conf.max() <= 99 and np.any(conf < 50)
    assert sum(object_corners(o)[1] for o in objs) == 2, "expected two zero-corner boxes (fallback)"
    # the noise is a few mm: a frame with both objects OK and confident sees the truth within ~2 cm
    both = [m for m in msgs if len(m.objects) == 2
            and all(o.tracking_state == TRACKING_OK and o.confidence >= 50 for o in m.objects)]
    assert len(both) >= 10
    for m in both:
        s = target_sphere_from_objects(m)
        assert np.linalg.norm(s.center - truth.center) < 0.02 and abs(s.radius - truth.radius) < 0.02

    js = decoded(bag, gen.JOINT_TOPIC)
    assert 100 <= len(js) <= 130  # 30 Hz for 4 s
    home = np.array(gt["start_state"]["position"])
    for m in js:
        assert list(m.name) == list(gen.UR_JOINTS)
        assert np.max(np.abs(m.position - home)) < 1e-3


def test_malformed_bag_has_an_unknown_type_and_a_corrupt_message():
    bag = FIXTURES / "malformed_s4"
    gt = gen.load_ground_truth(bag)["malformed"]
    store = make_typestore()
    with Reader(bag) as reader:
        types = {c.topic: c.msgtype for c in reader.connections}
        assert types[gen.UNKNOWN_TOPIC] == gen.UNKNOWN_TYPE
        bad = []
        for conn, t, raw in reader.messages([c for c in reader.connections if c.topic == gen.OBJECTS_TOPIC]):
            try:
                store.deserialize_cdr(raw, conn.msgtype)
            except Exception:  # noqa: BLE001
                bad.append(t)
    assert bad == [gt["corrupt_timestamp_ns"]]


def test_sqlite3_storage(tmp_path):
    gen.generate_bag(tmp_path / "s", seed=2, duration=1.0, storage="sqlite3")
    assert list((tmp_path / "s").glob("*.db3"))
    gen.generate_bag(tmp_path / "m", seed=2, duration=1.0)
    assert read_messages(tmp_path / "s") == read_messages(tmp_path / "m")


def test_cli_errors_are_one_clear_line(tmp_path):
    r = subprocess.run([sys.executable, "-m", "vistamp_ros.ros.bags.generate", "--out", str(tmp_path / "x"),
                        "--placement", "kitchen"], capture_output=True, text=True, timeout=60)
    assert r.returncode == 1
    assert "no target region of group 'kitchen'" in r.stderr and "shelf_1" in r.stderr


# ---------------------------------------------------------------------------------------------------------------
# replay <-> record over DDS


class InProcessNode:
    def __init__(self, domain_id: int, name: str):
        import rclpy

        self.context = rclpy.Context()
        rclpy.init(context=self.context, domain_id=domain_id)
        self.node = rclpy.create_node(name, context=self.context)

    def close(self):
        self.node.destroy_node()
        self.context.try_shutdown()


def _popen(args, env, log_path):
    log = open(log_path, "w")
    proc = subprocess.Popen([sys.executable, "-m", *args], env=env, stdout=log, stderr=subprocess.STDOUT)
    proc._log = log  # closed by _finish
    return proc


def _finish(proc, timeout=60.0):
    try:
        proc.wait(timeout=timeout)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.wait(timeout=5)
    proc._log.close()
    return proc.returncode


def _recorded_in_process(ros_env, topics, out, replay_args, tmp_path, **record_kw):
    """Record `topics` here while `vistamp-replay replay_args` runs in a subprocess; returns (stats, replay log)."""
    from vistamp_ros.ros.bags.record import record

    peer = InProcessNode(ros_env.domain_id, "test_recorder")
    replay = None
    try:
        started = threading.Event()
        result = {}

        def run():
            try:
                result["stats"] = record(topics, out, peer.node, on_ready=started.set, **record_kw)
            except Exception as exc:  # noqa: BLE001
                result["error"] = exc
                started.set()

        th = threading.Thread(target=run)
        th.start()
        replay = _popen(["vistamp_ros.ros.bags.replay", *replay_args, "--wait-for-subscribers", str(DISCOVERY)],
                        ros_env.env, tmp_path / "replay.log")
        rc = _finish(replay, timeout=90)
        th.join(timeout=60)
        log = (tmp_path / "replay.log").read_text()
        assert "error" not in result, f"{result.get('error')}\nreplay:\n{log}"
        assert rc == 0, log
        return result["stats"], log
    finally:
        if replay is not None and replay.poll() is None:
            replay.kill()
        peer.close()


@pytest.mark.ros
def test_replay_to_record_round_trip_keeps_bytes_order_and_rate(ros_env, tmp_path):
    src = FIXTURES / "table_s1"
    want = read_messages(src)
    n_total = sum(len(v) for v in want.values())
    out = tmp_path / "rec"
    stats, log = _recorded_in_process(
        ros_env, [gen.OBJECTS_TOPIC, gen.JOINT_TOPIC], out, [str(src), "--rate", "4"], tmp_path,
        max_messages=n_total, duration=60.0, wait_timeout=DISCOVERY,
    )
    assert stats.stop_reason == f"{n_total} messages", (stats.summary(), log)
    got = read_messages(out)
    for topic in want:
        assert [d for _t, d in got[topic]] == [d for _t, d in want[topic]], f"{topic} differs"
    # --rate 4: the 3.97 s of the bag take about 1 s (generous bounds: rate 1 would take 4 s)
    times = np.array(sorted(t for v in got.values() for t, _d in v)) / 1e9
    span = times[-1] - times[0]
    assert 0.5 < span < 3.0, span
    # connection metadata: full definitions, and the digest is the type hash the live publisher announced
    with Reader(out) as reader, Reader(src) as original:
        meta = {c.topic: c for c in reader.connections}
        orig = {c.topic: c for c in original.connections}
        for topic in want:
            assert meta[topic].msgtype == orig[topic].msgtype
            assert meta[topic].digest == orig[topic].digest
            assert meta[topic].msgdef.format == MessageDefinitionFormat.MSG
        assert "zed_msgs/Object" in meta[gen.OBJECTS_TOPIC].msgdef.data
        assert meta[gen.JOINT_TOPIC].ext.offered_qos_profiles, "offered QoS not recorded"


@pytest.mark.ros
def test_malformed_bag_replay_warns_and_goes_on(ros_env, tmp_path):
    """Both tools as subprocesses (the console-script entry points' main())."""
    src = FIXTURES / "malformed_s4"
    gt = gen.load_ground_truth(src)["malformed"]
    want = read_messages(src)
    good = {gen.JOINT_TOPIC: [d for _t, d in want[gen.JOINT_TOPIC]],
            gen.OBJECTS_TOPIC: [d for t, d in want[gen.OBJECTS_TOPIC] if t != gt["corrupt_timestamp_ns"]]}
    n_good = sum(len(v) for v in good.values())
    out = tmp_path / "rec"
    rec = _popen(["vistamp_ros.ros.bags.record", "--topics", gen.OBJECTS_TOPIC, gen.JOINT_TOPIC,
                  "-o", str(out), "--max-messages", str(n_good), "--duration", "60",
                  "--wait-timeout", str(DISCOVERY)], ros_env.env, tmp_path / "record.log")
    rep = _popen(["vistamp_ros.ros.bags.replay", str(src), "--rate", "4", "--wait-for-subscribers", str(DISCOVERY)],
                 ros_env.env, tmp_path / "replay.log")
    rc_rep = _finish(rep, timeout=90)
    rc_rec = _finish(rec, timeout=60)
    rep_log, rec_log = (tmp_path / "replay.log").read_text(), (tmp_path / "record.log").read_text()
    assert rc_rep == 0 and rc_rec == 0, f"replay:\n{rep_log}\nrecord:\n{rec_log}"
    assert f"skipping topic {gen.UNKNOWN_TOPIC}: type {gen.UNKNOWN_TYPE} cannot be imported" in rep_log
    assert (f"skipping message on {gen.OBJECTS_TOPIC} (zed_msgs/msg/ObjectsStamped) at "
            f"t={gt['corrupt_timestamp_ns']} ns") in rep_log
    assert "cannot deserialize" in rep_log
    got = read_messages(out)
    assert set(got) == set(good)
    for topic, data in good.items():
        assert [d for _t, d in got[topic]] == data, f"{topic} differs"
    assert f"stopped: {n_good} messages" in rec_log


@pytest.mark.ros
def test_replay_loop_until_sigint_and_record_until_sigint(ros_env, tmp_path):
    src = FIXTURES / "shelf3_s3"
    n_joint = len(read_messages(src)[gen.JOINT_TOPIC])
    out = tmp_path / "rec"
    rec = _popen(["vistamp_ros.ros.bags.record", "--topics", gen.JOINT_TOPIC, "-o", str(out),
                  "--wait-timeout", str(DISCOVERY)], ros_env.env, tmp_path / "record.log")
    rep = _popen(["vistamp_ros.ros.bags.replay", str(src), "--topics", gen.JOINT_TOPIC, "--rate", "8", "--loop",
                  "--wait-for-subscribers", str(DISCOVERY)], ros_env.env, tmp_path / "replay.log")
    try:
        # wait until more than one pass arrived: the recorder writes on the fly, count via its log? no: poll the
        # replay's progress by time, generously (each pass takes ~0.5 s at rate 8, discovery up to a few s)
        deadline = time.monotonic() + 40
        while time.monotonic() < deadline and "replaying" not in (tmp_path / "replay.log").read_text():
            time.sleep(0.2)
        time.sleep(3.0)
        assert rep.poll() is None, "--loop replay ended by itself"
        rep.send_signal(signal.SIGINT)
        assert _finish(rep, timeout=20) == 0
        time.sleep(0.5)
        rec.send_signal(signal.SIGINT)
        assert _finish(rec, timeout=20) == 0
    finally:
        for p in (rep, rec):
            if p.poll() is None:
                p.kill()
    rep_log, rec_log = (tmp_path / "replay.log").read_text(), (tmp_path / "record.log").read_text()
    assert "interrupted" in rep_log, rep_log
    assert "stopped: signal" in rec_log, rec_log
    got = read_messages(out)[gen.JOINT_TOPIC]  # the bag was closed properly: readable
    assert len(got) > n_joint, f"{len(got)} messages: no second pass"
    want = [d for _t, d in read_messages(src)[gen.JOINT_TOPIC]]
    # every pass replays the bag in order: the recording is the bag repeated (a pass may be cut at the end)
    first = want.index(got[0][1])
    data = [d for _t, d in got]
    assert data == [want[(first + k) % n_joint] for k in range(len(data))]


@pytest.mark.ros
def test_replay_topic_filter_and_missing_topics(ros_env, tmp_path):
    from vistamp_ros.ros.bags.replay import ReplayError, replay

    peer = InProcessNode(ros_env.domain_id, "test_replayer")
    try:
        stats = replay(FIXTURES / "table_s1", peer.node, rate=100.0, topics=[gen.JOINT_TOPIC, "/nope"])
        assert set(stats.published) == {gen.JOINT_TOPIC}
        assert stats.published[gen.JOINT_TOPIC] == len(read_messages(FIXTURES / "table_s1")[gen.JOINT_TOPIC])
        with pytest.raises(ReplayError, match="nothing to replay"):
            replay(FIXTURES / "table_s1", peer.node, topics=["/nope"])
        with pytest.raises(ReplayError, match="does not exist"):
            replay(tmp_path / "missing", peer.node)
        # a single storage file works as well as the directory
        mcap = next((FIXTURES / "table_s1").glob("*.mcap"))
        stats = replay(mcap, peer.node, rate=100.0, topics=[gen.JOINT_TOPIC])
        assert stats.published[gen.JOINT_TOPIC] > 0
        # and sqlite3 bags
        gen.generate_bag(tmp_path / "sq", seed=3, duration=1.0, storage="sqlite3")
        stats = replay(tmp_path / "sq", peer.node, rate=100.0)
        assert stats.published == {t: len(v) for t, v in read_messages(tmp_path / "sq").items()}
    finally:
        peer.close()


@pytest.mark.ros
def test_record_reports_topics_that_never_appear(ros_env, tmp_path):
    r = subprocess.run([sys.executable, "-m", "vistamp_ros.ros.bags.record", "--topics", "/never_published",
                        "-o", str(tmp_path / "rec"), "--wait-timeout", "2"],
                       env=ros_env.env, capture_output=True, text=True, timeout=60)
    assert r.returncode == 1
    assert "/never_published" in r.stderr and "appeared within 2 s" in r.stderr
    assert not (tmp_path / "rec").exists()
