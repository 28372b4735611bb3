"""Message types for bag tools: a rosbags typestore that knows ROS 2 Jazzy, vistamp_msgs, zed_msgs and any installed
.msg.

rosbags ships every standard Jazzy type. Other types are registered from their `.msg` text: the packages of
`msg_defs/` (vistamp_msgs, zed_msgs, ...) from the checkout or the installed share, anything else from
`<prefix>/share/<package>/msg/<Name>.msg` of the ament prefixes (AMENT_PREFIX_PATH and the interpreter's prefix).

Also: `import_msg_class("sensor_msgs/msg/JointState")` -> the rclpy message class (imports only, no rclpy).
"""

from __future__ import annotations

import importlib
import os
import sys
from pathlib import Path

from rosbags.typesys import Stores, TypesysError, get_types_from_msg, get_typestore
from rosbags.typesys.store import Typestore

VISTAMP_MSGS = "vistamp_msgs"
ZED_MSGS = "zed_msgs"
REGISTERED = (VISTAMP_MSGS, ZED_MSGS)  # the packages every typestore of make_typestore() knows


class TypeNotFound(LookupError):
    """A message type that can't be imported or registered; the message says which and why."""


def split_msgtype(msgtype: str) -> tuple[str, str, str]:
    """"pkg/msg/Name" or "pkg/Name" -> ("pkg", "msg", "Name")."""
    parts = msgtype.strip().split("/")
    if len(parts) == 2:
        parts = [parts[0], "msg", parts[1]]
    if len(parts) != 3 or not all(parts):
        raise TypeNotFound(f"bad message type name {msgtype!r} (expected 'package/msg/Name')")
    return parts[0], parts[1], parts[2]


def import_msg_class(msgtype: str):
    """The generated Python class of `msgtype` ("sensor_msgs/msg/JointState" -> sensor_msgs.msg.JointState)."""
    pkg, sub, name = split_msgtype(msgtype)
    try:
        module = importlib.import_module(f"{pkg}.{sub}")
    except ImportError as exc:
        raise TypeNotFound(f"cannot import message type {msgtype!r}: package {pkg!r} is not installed ({exc})") from None
    try:
        cls = getattr(module, name)
    except AttributeError:
        raise TypeNotFound(f"cannot import message type {msgtype!r}: {pkg}.{sub} has no {name!r}") from None
    return cls


def ament_prefixes() -> list[Path]:
    out: list[Path] = []
    for entry in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep):
        if entry:
            out.append(Path(entry))
    out.append(Path(sys.prefix))
    seen: set[Path] = set()
    uniq = []
    for p in out:
        if p not in seen:
            seen.add(p)
            uniq.append(p)
    return uniq


def interface_dir(package: str = VISTAMP_MSGS) -> Path:
    """An interface package's directory (holding msg/): the checkout's msg_defs/<package>, else its share."""
    try:
        from vistamp_ros.paths import source_root

        local = source_root() / "msg_defs" / package
        if (local / "msg").is_dir():
            return local
    except Exception:  # pragma: no cover - paths always importable in this package
        pass
    for prefix in ament_prefixes():
        share = prefix / "share" / package
        if (share / "msg").is_dir():
            return share
    raise TypeNotFound(
        f"cannot find the {package} .msg files: neither msg_defs/{package} in the checkout nor "
        f"share/{package}/msg in any ament prefix"
    )


def find_msg_file(msgtype: str) -> Path | None:
    pkg, sub, name = split_msgtype(msgtype)
    candidates = []
    if pkg in REGISTERED:
        try:
            candidates.append(interface_dir(pkg) / sub / f"{name}.msg")
        except TypeNotFound:
            pass
    for prefix in ament_prefixes():
        candidates.append(prefix / "share" / pkg / sub / f"{name}.msg")
    for path in candidates:
        if path.is_file():
            return path
    return None


def _referenced_types(fielddefs) -> set[str]:
    """Type names referenced by the fields of parsed definitions (rosbags Typesdict)."""
    out: set[str] = set()

    def walk(desc):
        if isinstance(desc, tuple):
            for item in desc:
                walk(item)
        elif isinstance(desc, str) and desc.count("/") == 2:
            out.add(desc)

    for _name, (_consts, fields) in fielddefs.items():
        for _fname, desc in fields:
            walk(desc)
    return out


def ensure_type(store: Typestore, msgtype: str, _depth: int = 0) -> None:
    """Make `msgtype` known to `store`, registering it (and what it uses) from installed .msg files."""
    pkg, sub, name = split_msgtype(msgtype)
    full = f"{pkg}/{sub}/{name}"
    if full in store.fielddefs:
        return
    if _depth > 32:
        raise TypeNotFound(f"message type {full!r}: definitions nest too deep")
    path = find_msg_file(full)
    if path is None:
        raise TypeNotFound(
            f"no definition for message type {full!r}: not a ROS 2 Jazzy type and no {pkg}/{sub}/{name}.msg in "
            f"{[str(p / 'share') for p in ament_prefixes()]}"
        )
    try:
        typs = get_types_from_msg(path.read_text(), full)
    except TypesysError as exc:
        raise TypeNotFound(f"cannot parse {path} for {full!r}: {exc}") from None
    for dep in sorted(_referenced_types(typs) - {full}):
        ensure_type(store, dep, _depth + 1)
    store.register(typs)


def register_package(store: Typestore, package: str) -> None:
    """Register every message of an interface package from its .msg text (idempotent)."""
    typs = {}
    for path in sorted((interface_dir(package) / "msg").glob("*.msg")):
        typs.update(get_types_from_msg(path.read_text(), f"{package}/msg/{path.stem}"))
    store.register(typs)


def make_typestore(with_vistamp: bool = True) -> Typestore:
    """A Jazzy typestore, with vistamp_msgs and zed_msgs (the subset in msg_defs/) registered."""
    store = get_typestore(Stores.ROS2_JAZZY)
    if with_vistamp:
        for package in REGISTERED:
            register_package(store, package)
    return store
