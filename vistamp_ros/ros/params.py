"""Parameter helpers shared by perception_node and planner_node."""

from __future__ import annotations

from typing import Callable


def declarer(node) -> Callable:
    """p(name, default, descriptor=None): declare the parameter on `node` and return its value."""

    def p(name, default, descriptor=None):
        if descriptor is None:
            return node.declare_parameter(name, default).value
        return node.declare_parameter(name, default, descriptor).value

    return p


def float_param(value, name: str, error: type[Exception] = ValueError) -> float:
    """A numeric parameter as a float (integers accepted too: `-p min_confidence:=50`); `error` when it is a bool or
    not a number."""
    if isinstance(value, bool):
        raise error(f"parameter {name} must be a number, got {value!r}")
    try:
        return float(value)
    except (TypeError, ValueError):
        raise error(f"parameter {name} must be a number, got {value!r}") from None


def setup_or_destroy(node, setup: Callable[[], None], error: type[Exception], config_errors: tuple) -> None:
    """Run `setup()` for `node`; if it raises, destroy the node first: one of `config_errors` (rclpy's parameter
    exceptions) becomes `error` with its type and message, anything else is raised again."""
    try:
        setup()
    except config_errors as exc:
        node.destroy_node()
        raise error(f"{type(exc).__name__}: {exc}") from None
    except BaseException:
        node.destroy_node()
        raise


def import_message_type(name: str, fields: tuple[str, ...], what: str, error: type[Exception] = ValueError,
                        hints: dict[str, str] | None = None):
    """A message type parameter ("pkg/msg/Name" or "pkg/Name") -> the generated class, which must have ``fields``
    (duck typing: any type with them works, e.g. zed_msgs or moveit_msgs ones); ``error`` naming the problem
    otherwise (``what`` describes the expected message; ``hints``: package -> how to install it)."""
    import importlib

    parts = name.strip().split("/")
    if len(parts) == 2:
        parts = [parts[0], "msg", parts[1]]
    if len(parts) != 3 or not all(parts):
        raise error(f"message type {name!r} is not of the form 'package/msg/Name'")
    pkg, sub, cls_name = parts
    try:
        module = importlib.import_module(f"{pkg}.{sub}")
    except ImportError as exc:
        hint = (hints or {}).get(pkg, "")
        raise error(f"message type {name!r}: package {pkg!r} is not installed{hint}: {exc}") from None
    cls = getattr(module, cls_name, None)
    if cls is None:
        raise error(f"message type {name!r}: {pkg}.{sub} has no message {cls_name!r}")
    have = getattr(cls, "get_fields_and_field_types", lambda: {})()
    missing = [f for f in fields if f not in have]
    if missing:
        raise error(f"message type {name!r} has no {' and '.join(repr(f) for f in missing)} field(s): not {what}")
    return cls


def print_help_if_asked(argv, doc: str, prog: str) -> bool:
    """True (after printing ``doc``, the node's module docstring) when ``-h`` / ``--help`` comes before any
    ``--ros-args`` in ``argv`` (sys.argv-style: the program first); a node then exits instead of starting."""
    words = list(argv[1:])
    own = words[:words.index("--ros-args")] if "--ros-args" in words else words
    if "-h" not in own and "--help" not in own:
        return False
    print(f"usage: {prog} [--ros-args -p name:=value ...]\n\n{doc.strip()}")
    return True
