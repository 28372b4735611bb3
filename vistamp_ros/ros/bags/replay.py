"""Replay a rosbag2 bag (MCAP or sqlite3) into the live ROS graph, like `ros2 bag play`, without rosbag2.

    vistamp-replay BAG [--rate 1.0] [--topics /a /b] [--loop] [--delay 0] [--wait-for-subscribers 10]

BAG is a bag directory (with metadata.yaml) or a single .mcap / .db3 file. One publisher per topic, of the type the
bag names (imported from its Python package: ``sensor_msgs/msg/JointState`` -> ``sensor_msgs.msg.JointState``);
messages go out as the recorded CDR bytes (``Publisher.publish(bytes)``), at the recorded spacing divided by
``--rate``. QoS follows the recorded offered profiles (best effort only if every recorded publisher was best
effort; transient local if any was), keep-last ``--qos-depth``.

Robust to bad bags: a topic whose type cannot be imported is skipped with a warning naming topic and type; each
message is first deserialised with rosbags (``deserialize_cdr``, from the definitions stored in the bag, the ROS 2
Jazzy types, vistamp_msgs and installed .msg files) and one that fails is skipped with a warning naming topic, type
and timestamp. Replay goes on in both cases; the summary at the end counts what was published and skipped.
"""

from __future__ import annotations

import argparse
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Iterable

from rosbags.interfaces import MessageDefinitionFormat, QosDurability, QosReliability
from rosbags.rosbag2 import Reader
from rosbags.typesys import get_types_from_msg

from vistamp_ros.ros.bags.common import cli_node, parse_with_ros_args
from vistamp_ros.ros.bags.types import TypeNotFound, ensure_type, import_msg_class, make_typestore

MAX_WARNINGS_PER_TOPIC = 10


class ReplayError(RuntimeError):
    pass


@dataclass
class ReplayStats:
    published: dict[str, int] = field(default_factory=dict)
    skipped_messages: dict[str, int] = field(default_factory=dict)  # topic -> count of undeserialisable messages
    skipped_topics: dict[str, str] = field(default_factory=dict)  # topic -> reason
    loops: int = 0
    interrupted: bool = False

    def summary(self) -> str:
        pub = ", ".join(f"{t}: {n}" for t, n in sorted(self.published.items())) or "nothing"
        parts = [f"published {pub}"]
        if self.skipped_messages:
            parts.append(
                "skipped corrupt " + ", ".join(f"{t}: {n}" for t, n in sorted(self.skipped_messages.items()))
            )
        if self.skipped_topics:
            parts.append("skipped topics " + ", ".join(sorted(self.skipped_topics)))
        return "; ".join(parts)


def resolve_bag_path(path: str | Path) -> Path:
    """A bag directory or one storage file; a storage file inside a bag directory means the directory."""
    p = Path(path)
    if not p.exists():
        raise ReplayError(f"bag {p} does not exist")
    if p.is_file() and (p.parent / "metadata.yaml").is_file():
        return p.parent
    if p.is_dir() and not (p / "metadata.yaml").is_file():
        raise ReplayError(f"{p} is a directory without metadata.yaml: not a rosbag2 bag")
    return p


def _qos_for(connections, depth: int):
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

    profiles = [q for c in connections for q in getattr(c.ext, "offered_qos_profiles", []) or []]
    reliability = ReliabilityPolicy.RELIABLE
    if profiles and all(q.reliability == QosReliability.BEST_EFFORT for q in profiles):
        reliability = ReliabilityPolicy.BEST_EFFORT
    durability = DurabilityPolicy.VOLATILE
    if any(q.durability == QosDurability.TRANSIENT_LOCAL for q in profiles):
        durability = DurabilityPolicy.TRANSIENT_LOCAL
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=depth, reliability=reliability, durability=durability)


def _register_bag_types(store, connections, warn: Callable[[str], None]) -> None:
    """Teach the typestore the definitions stored in the bag (when it lacks the type)."""
    for conn in connections:
        if conn.msgtype in store.fielddefs:
            continue
        if conn.msgdef.format == MessageDefinitionFormat.MSG and conn.msgdef.data.strip():
            try:
                store.register(get_types_from_msg(conn.msgdef.data, conn.msgtype))
                continue
            except Exception as exc:  # noqa: BLE001 - a bad stored definition must not stop the replay
                warn(f"topic {conn.topic}: stored definition of {conn.msgtype} is unusable ({exc})")
        try:
            ensure_type(store, conn.msgtype)
        except TypeNotFound:
            pass


def _fmt_time(t_ns: int, t0_ns: int) -> str:
    return f"t={t_ns} ns (+{(t_ns - t0_ns) / 1e9:.3f} s)"


def replay(
    bag: str | Path,
    node,
    *,
    rate: float = 1.0,
    topics: Iterable[str] | None = None,
    loop: bool = False,
    delay: float = 0.0,
    wait_for_subscribers: float = 0.0,
    qos_depth: int = 100,
    check: bool = True,
    should_stop: Callable[[], bool] = lambda: False,
) -> ReplayStats:
    """Publish the messages of `bag` through `node` (an rclpy Node) with the recorded timing scaled by `rate`.

    `wait_for_subscribers` > 0: before the first message, wait up to that many seconds until every publisher has
    at least one subscriber (volatile publishers drop what is sent before a subscriber is matched).
    `should_stop()` is polled between messages (for SIGINT/SIGTERM or tests).
    """
    import rclpy
    from rclpy.duration import Duration

    if not (rate > 0):
        raise ReplayError(f"--rate must be > 0, got {rate}")
    log = node.get_logger()
    path = resolve_bag_path(bag)
    store = make_typestore()
    stats = ReplayStats()
    warned: dict[str, int] = {}

    with Reader(path) as reader:
        conns = list(reader.connections)
        in_bag = sorted({c.topic for c in conns})
        wanted = set(topics) if topics else None
        if wanted:
            for t in sorted(wanted - set(in_bag)):
                log.warning(f"topic {t} is not in the bag (bag topics: {in_bag})")
            conns = [c for c in conns if c.topic in wanted]
        _register_bag_types(store, conns, log.warning)

        publishers = {}
        topic_type: dict[str, str] = {}
        for conn in conns:
            if conn.topic in stats.skipped_topics:
                continue
            if conn.topic in topic_type:
                if topic_type[conn.topic] != conn.msgtype:
                    log.warning(
                        f"topic {conn.topic} has connections of two types ({topic_type[conn.topic]}, "
                        f"{conn.msgtype}): skipping the {conn.msgtype} ones"
                    )
                continue
            try:
                cls = import_msg_class(conn.msgtype)
            except TypeNotFound as exc:
                reason = f"type {conn.msgtype} cannot be imported ({exc})"
                stats.skipped_topics[conn.topic] = reason
                log.warning(f"skipping topic {conn.topic}: {reason}; replay goes on without it")
                continue
            same_topic = [c for c in conns if c.topic == conn.topic and c.msgtype == conn.msgtype]
            publishers[conn.topic] = node.create_publisher(cls, conn.topic, _qos_for(same_topic, qos_depth))
            topic_type[conn.topic] = conn.msgtype
            stats.published[conn.topic] = 0
            if check and conn.msgtype not in store.fielddefs:
                log.warning(
                    f"topic {conn.topic}: no definition of {conn.msgtype} to check messages with; "
                    "publishing them unchecked"
                )
        if not publishers:
            raise ReplayError(f"nothing to replay from {path}: {stats.skipped_topics or 'no matching topics'}")
        play_conns = [c for c in conns if topic_type.get(c.topic) == c.msgtype]

        if wait_for_subscribers > 0:
            deadline = time.monotonic() + wait_for_subscribers
            while time.monotonic() < deadline and not should_stop():
                if all(p.get_subscription_count() > 0 for p in publishers.values()):
                    break
                time.sleep(0.05)
            lonely = [t for t, p in publishers.items() if p.get_subscription_count() == 0]
            if lonely:
                log.warning(f"no subscriber after {wait_for_subscribers:g} s on {lonely}; publishing anyway")
        if delay > 0:
            time.sleep(delay)

        t0_bag = reader.start_time
        log.info(
            f"replaying {path} ({reader.message_count} messages, {reader.duration / 1e9:.2f} s) at rate {rate:g}: "
            f"{sorted(publishers)}"
        )
        while True:
            t0_wall = time.monotonic()
            sent_before = sum(stats.published.values())
            for conn, t_ns, raw in reader.messages(connections=play_conns):
                if should_stop() or not rclpy.ok(context=node.context):
                    stats.interrupted = True
                    break
                target = t0_wall + (t_ns - t0_bag) / 1e9 / rate
                while True:
                    remaining = target - time.monotonic()
                    if remaining <= 0 or should_stop():
                        break
                    time.sleep(min(remaining, 0.1))
                data = bytes(raw)
                if check and conn.msgtype in store.fielddefs:
                    try:
                        store.deserialize_cdr(data, conn.msgtype)
                    except Exception as exc:  # noqa: BLE001 - any failure means "do not publish it"
                        stats.skipped_messages[conn.topic] = stats.skipped_messages.get(conn.topic, 0) + 1
                        n = warned[conn.topic] = warned.get(conn.topic, 0) + 1
                        if n <= MAX_WARNINGS_PER_TOPIC:
                            log.warning(
                                f"skipping message on {conn.topic} ({conn.msgtype}) at {_fmt_time(t_ns, t0_bag)}: "
                                f"cannot deserialize {len(data)} bytes: {exc}"
                            )
                        continue
                publishers[conn.topic].publish(data)
                stats.published[conn.topic] += 1
            else:
                stats.loops += 1
                if loop and sum(stats.published.values()) > sent_before:
                    continue
            break
        for topic, pub in publishers.items():
            if not pub.wait_for_all_acked(Duration(seconds=5)):
                log.warning(f"not every subscriber of {topic} acknowledged the last messages within 5 s")
    log.info(stats.summary())
    return stats


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="vistamp-replay", description=__doc__.split("\n\n")[0])
    parser.add_argument("bag", help="bag directory (metadata.yaml) or a .mcap / .db3 file")
    parser.add_argument("--rate", type=float, default=1.0, help="time factor: 2 plays twice as fast (default 1)")
    parser.add_argument("--topics", nargs="+", default=None, help="replay only these topics")
    parser.add_argument("--loop", action="store_true", help="start over at the end, until interrupted")
    parser.add_argument("--delay", type=float, default=0.0, help="seconds to sleep before the first message")
    parser.add_argument(
        "--wait-for-subscribers",
        type=float,
        default=0.0,
        metavar="SECONDS",
        help="wait up to SECONDS for a subscriber on every topic before starting (default: don't wait)",
    )
    parser.add_argument("--qos-depth", type=int, default=100, help="keep-last depth of the publishers")
    parser.add_argument("--no-check", action="store_true", help="publish without deserialising each message first")
    parser.add_argument("--node-name", default="vistamp_replay")
    args, ros_args = parse_with_ros_args(parser, argv)

    code = 0
    with cli_node(args.node_name, ros_args) as (node, should_stop):
        try:
            stats = replay(
                args.bag,
                node,
                rate=args.rate,
                topics=args.topics,
                loop=args.loop,
                delay=args.delay,
                wait_for_subscribers=args.wait_for_subscribers,
                qos_depth=args.qos_depth,
                check=not args.no_check,
                should_stop=should_stop,
            )
            if stats.interrupted:
                node.get_logger().info("interrupted")
        except (ReplayError, OSError) as exc:
            node.get_logger().error(str(exc))
            code = 1
        except Exception as exc:  # noqa: BLE001 - e.g. a rosbags ReaderError on an unreadable bag
            node.get_logger().error(f"cannot replay {args.bag}: {type(exc).__name__}: {exc}")
            code = 1
    return code


if __name__ == "__main__":
    sys.exit(main())
