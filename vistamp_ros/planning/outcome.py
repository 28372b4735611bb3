"""What a planner's search returns before post-processing (shortcutting, verification, packaging)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from vistamp_ros.planning.status import Status


@dataclass
class SearchOutcome:
    status: Status
    message: str
    path: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))
    stats: dict = field(default_factory=dict)
    node_ids: list | None = None  # roadmap planners: the roadmap nodes of the path (for blocking a bad edge)

    @staticmethod
    def found(path: np.ndarray, **stats) -> "SearchOutcome":
        return SearchOutcome(Status.SUCCESS, "found a path to a state that sees the target", np.asarray(path), stats)

    @staticmethod
    def timed_out(message: str, **stats) -> "SearchOutcome":
        return SearchOutcome(Status.TIMED_OUT, message, stats=stats)
