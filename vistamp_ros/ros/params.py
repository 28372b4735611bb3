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
