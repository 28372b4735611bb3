"""Record topics of the live ROS graph into a rosbag2 bag (MCAP or sqlite3), like `ros2 bag record`, without rosbag2.

    vistamp-record --topics /zed/zed_node/obj_det/objects /joint_states [-o OUT] [--duration 10]
                   [--max-messages N] [--wait-timeout 10] [--storage mcap]

Topic types are taken from the graph (``get_topic_names_and_types``), waiting up to ``--wait-timeout`` seconds for
every requested topic to appear (missing ones are reported and left out; none found is an error). Subscriptions
are raw (``raw=True``): the CDR bytes are written unchanged, stamped with the receive time. The QoS adapts to the
publishers (best effort if any is, transient local only if all are); their offered profiles go into the bag.

Connection metadata is complete: standard ROS 2 Jazzy types come from the rosbags typestore, vistamp_msgs from its
.msg text (checkout or installed share), any other type from ``share/<pkg>/msg/<Name>.msg`` of the ament prefixes;
if no definition exists anywhere, the type name and the publisher's type hash are written with an empty definition
(and a warning). Stops after ``--duration`` seconds, ``--max-messages`` messages in total, SIGINT or SIGTERM; the
bag is closed properly in every case.
"""

from __future__ import annotations

import argparse
import sys
import time
from dataclasses import dataclass, field
from datetime import datetime
from pathlib import Path
from typing import Callable, Iterable

from rosbags.interfaces import Qos, QosDurability, QosHistory, QosLiveliness, QosReliability, QosTime
from rosbags.rosbag2 import StoragePlugin, Writer

from vistamp_ros.ros.bags.common import cli_node, parse_with_ros_args
from vistamp_ros.ros.bags.types import TypeNotFound, ensure_type, import_msg_class, make_typestore

_INFINITE = QosTime(2147483647, 4294967295)  # rosbag2's "infinite" duration


class RecordError(RuntimeError):
    pass


@dataclass
class RecordStats:
    path: Path
    counts: dict[str, int] = field(default_factory=dict)
    types: dict[str, str] = field(default_factory=dict)
    missing: list[str] = field(default_factory=list)
    stop_reason: str = ""

    @property
    def total(self) -> int:
        return sum(self.counts.values())

    def summary(self) -> str:
        counts = ", ".join(f"{t}: {n}" for t, n in sorted(self.counts.items()))
        miss = f"; never appeared: {self.missing}" if self.missing else ""
        return f"wrote {self.total} messages to {self.path} ({counts}){miss}; stopped: {self.stop_reason}"


def _qos_time(duration) -> QosTime:
    ns = int(getattr(duration, "nanoseconds", 0))
    if ns <= 0:
        return QosTime(0, 0)
    if ns >= 2**62:
        return _INFINITE
    sec, nsec = divmod(ns, 10**9)
    return QosTime(min(sec, _INFINITE.sec), nsec)


def _enum(cls, value):
    name = getattr(value, "name", str(value)).upper()
    return cls[name] if name in cls.__members__ else cls.UNKNOWN


def to_bag_qos(profile) -> Qos:
    """rclpy QoSProfile -> rosbags Qos (for offered_qos_profiles of the connection)."""
    return Qos(
        history=_enum(QosHistory, profile.history),
        depth=int(profile.depth),
        reliability=_enum(QosReliability, profile.reliability),
        durability=_enum(QosDurability, profile.durability),
        deadline=_qos_time(profile.deadline),
        lifespan=_qos_time(profile.lifespan),
        liveliness=_enum(QosLiveliness, profile.liveliness),
        liveliness_lease_duration=_qos_time(profile.liveliness_lease_duration),
        avoid_ros_namespace_conventions=bool(profile.avoid_ros_namespace_conventions),
    )


def _subscription_qos(pub_infos, depth: int):
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

    profiles = [i.qos_profile for i in pub_infos]
    reliability = ReliabilityPolicy.RELIABLE
    if any(p.reliability == ReliabilityPolicy.BEST_EFFORT for p in profiles):
        reliability = ReliabilityPolicy.BEST_EFFORT
    durability = DurabilityPolicy.VOLATILE
    if profiles and all(p.durability == DurabilityPolicy.TRANSIENT_LOCAL for p in profiles):
        durability = DurabilityPolicy.TRANSIENT_LOCAL
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=depth, reliability=reliability, durability=durability)


def _type_hash_str(pub_infos) -> str:
    for info in pub_infos:
        h = getattr(info, "topic_type_hash", None)
        value = getattr(h, "value", None)
        if value is not None and any(value):
            return "RIHS01_" + bytes(value).hex()
    return ""


def wait_for_topics(node, topics: list[str], timeout: float, should_stop=lambda: False) -> dict[str, list[str]]:
    """{topic: [types]} of the requested topics that appeared within `timeout` seconds."""
    deadline = time.monotonic() + timeout
    found: dict[str, list[str]] = {}
    while True:
        graph = dict(node.get_topic_names_and_types())
        found = {t: graph[t] for t in topics if t in graph and graph[t]}
        # a topic only counts once a publisher is there (a subscriber alone also creates it in the graph)
        found = {t: ty for t, ty in found.items() if node.count_publishers(t) > 0}
        if len(found) == len(topics) or time.monotonic() >= deadline or should_stop():
            return found
        time.sleep(0.05)


def record(
    topics: Iterable[str],
    out: str | Path,
    node,
    *,
    duration: float | None = None,
    max_messages: int | None = None,
    wait_timeout: float = 10.0,
    storage: str = "mcap",
    qos_depth: int = 100,
    should_stop: Callable[[], bool] = lambda: False,
    on_ready: Callable[[], None] | None = None,
) -> RecordStats:
    """Record `topics` through `node` into the new bag directory `out`; returns what was written.

    `duration` counts from the moment the subscriptions exist. `on_ready()` is called then (tests use it).
    """
    import rclpy
    from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor

    topics = [t if t.startswith("/") else "/" + t for t in topics]
    if not topics:
        raise RecordError("no topics to record")
    out = Path(out)
    if out.exists():
        raise RecordError(f"{out} exists already, not overwriting")
    plugin = {"mcap": StoragePlugin.MCAP, "sqlite3": StoragePlugin.SQLITE3}.get(storage)
    if plugin is None:
        raise RecordError(f"unknown storage {storage!r} (mcap or sqlite3)")
    log = node.get_logger()
    found = wait_for_topics(node, topics, wait_timeout, should_stop)
    stats = RecordStats(path=out, missing=[t for t in topics if t not in found])
    if stats.missing:
        log.warning(f"no publisher within {wait_timeout:g} s on {stats.missing}: not recording them")
    if not found:
        raise RecordError(f"none of the topics {topics} appeared within {wait_timeout:g} s")

    store = make_typestore()
    writer = Writer(out, version=9, storage_plugin=plugin)
    writer.open()
    try:
        state = {"stop": ""}
        subs = []
        for topic, types in found.items():
            msgtype = types[0]
            if len(types) > 1:
                log.warning(f"topic {topic} has several types {types}: recording {msgtype}")
            try:
                cls = import_msg_class(msgtype)
            except TypeNotFound as exc:
                log.warning(f"skipping topic {topic}: {exc}")
                stats.missing.append(topic)
                continue
            infos = node.get_publishers_info_by_topic(topic)
            offered = [to_bag_qos(i.qos_profile) for i in infos]
            try:
                ensure_type(store, msgtype)
                conn = writer.add_connection(topic, msgtype, typestore=store, offered_qos_profiles=offered)
            except TypeNotFound as exc:
                log.warning(f"topic {topic}: {exc}; writing the type name and hash without a definition")
                conn = writer.add_connection(
                    topic,
                    msgtype,
                    msgdef="",
                    rihs01=_type_hash_str(infos) or "RIHS01_" + "0" * 64,
                    offered_qos_profiles=offered,
                )
            stats.counts[topic] = 0
            stats.types[topic] = msgtype

            def _cb(data, _conn=conn, _topic=topic):
                if state["stop"]:
                    return
                writer.write(_conn, node.get_clock().now().nanoseconds, bytes(data))
                stats.counts[_topic] += 1
                if max_messages is not None and stats.total >= max_messages:
                    state["stop"] = f"{max_messages} messages"

            subs.append(node.create_subscription(cls, topic, _cb, _subscription_qos(infos, qos_depth), raw=True))
        if not subs:
            raise RecordError(f"no recordable topic among {topics}")
        log.info(f"recording {sorted(stats.counts)} to {out}")
        if on_ready is not None:
            on_ready()
        t_end = None if duration is None else time.monotonic() + duration
        executor = SingleThreadedExecutor(context=node.context)
        executor.add_node(node)
        try:
            while not state["stop"]:
                if should_stop():
                    state["stop"] = "signal"
                    break
                if not rclpy.ok(context=node.context):
                    state["stop"] = "shutdown"
                    break
                if t_end is not None and time.monotonic() >= t_end:
                    state["stop"] = f"{duration:g} s"
                    break
                timeout = 0.1 if t_end is None else max(0.0, min(0.1, t_end - time.monotonic()))
                executor.spin_once(timeout_sec=timeout)
        except KeyboardInterrupt:
            state["stop"] = "SIGINT"
        except ExternalShutdownException:
            state["stop"] = "shutdown"
        finally:
            executor.remove_node(node)
            executor.shutdown()
        stats.stop_reason = state["stop"]
        for sub in subs:
            node.destroy_subscription(sub)
    finally:
        writer.close()
    log.info(stats.summary())
    return stats


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="vistamp-record", description=__doc__.split("\n\n")[0])
    parser.add_argument("--topics", nargs="+", required=True, help="topics to record")
    parser.add_argument("-o", "--out", default=None, help="bag directory to create (default rosbag2_<date-time>)")
    parser.add_argument("--duration", type=float, default=None, help="stop after this many seconds")
    parser.add_argument("--max-messages", type=int, default=None, help="stop after this many messages in total")
    parser.add_argument("--wait-timeout", type=float, default=10.0, help="seconds to wait for the topics (10)")
    parser.add_argument("--storage", choices=("mcap", "sqlite3"), default="mcap")
    parser.add_argument("--qos-depth", type=int, default=100)
    parser.add_argument("--node-name", default="vistamp_record")
    args, ros_args = parse_with_ros_args(parser, argv)
    out = args.out or datetime.now().strftime("rosbag2_%Y_%m_%d-%H_%M_%S")

    code = 0
    with cli_node(args.node_name, ros_args) as (node, should_stop):
        try:
            stats = record(
                args.topics,
                out,
                node,
                duration=args.duration,
                max_messages=args.max_messages,
                wait_timeout=args.wait_timeout,
                storage=args.storage,
                qos_depth=args.qos_depth,
                should_stop=should_stop,
            )
            print(stats.summary(), flush=True)
        except (RecordError, OSError) as exc:
            node.get_logger().error(str(exc))
            code = 1
    return code


if __name__ == "__main__":
    sys.exit(main())
