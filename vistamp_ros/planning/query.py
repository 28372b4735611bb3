"""One planning query (OMPL's ProblemDefinition plus the query's scratch): made per plan, thrown away after it.

A ``Query`` binds a read-only ``World`` to what belongs to this request only: the start, the goal test (target,
alpha), the random generator, the deadline, the work counters, and two per-query relaxations the session sets:

* ``trusted_start``: a start the sphere model calls colliding but the exact meshes clear; edges leaving it that
  the fast tier rejects fall back to the exact checker (the fast tier is conservative);
* ``arm_window`` / ``node_ok``: when the session plans from the start's copy in the stow pose's winding, IK goals'
  arm angles are wrapped into the limits shifted by that offset, and roadmap paths keep to nodes inside them.

and ``rejected_goals``: roadmap nodes whose view the session's exact verifier rejected (the planners' goal test
passed them, the verifier's denser sample did not); when the session searches again, roadmap paths avoid ending
there.

The planners call the world through the query (``query.valid``, ``query.edge_valid``, ``query.sees``), which counts
the work and applies these relaxations; the world itself never changes during a query.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from vistamp_ros.geometry.primitives import Cone, Sphere
from vistamp_ros.planning.goal_test import GoalTest
from vistamp_ros.planning.world import World


NEAR_MISSES_KEPT = 32


@dataclass
class Counters:
    """Work done by one planning call, reported in PlanResult.stats."""

    state_checks: int = 0
    edge_checks: int = 0
    fov_checks: int = 0
    ik_calls: int = 0
    goals_found: int = 0
    seeing_beams: int = 0  # placed beams (aimed positions or states' beams) that passed the goal test
    phase_times: dict = field(default_factory=dict)
    # beams that passed the cheap 100-point filter but not the exact test (apex, axis), the latest
    # NEAR_MISSES_KEPT of them: a failed query reports how close they came (``best_near_miss``)
    near_misses: list = field(default_factory=list)

    def add_time(self, phase: str, seconds: float) -> None:
        self.phase_times[phase] = self.phase_times.get(phase, 0.0) + seconds

    def as_dict(self) -> dict:
        return {
            "state_checks": self.state_checks,
            "edge_checks": self.edge_checks,
            "fov_checks": self.fov_checks,
            "ik_calls": self.ik_calls,
            "goals_found": self.goals_found,
            "seeing_beams": self.seeing_beams,
            **{f"time_{k}": v for k, v in self.phase_times.items()},
        }


@dataclass
class Query:
    world: World
    goal: GoalTest
    start: np.ndarray
    rng: np.random.Generator
    deadline: float  # time.perf_counter() value after which the search stops
    counters: Counters = field(default_factory=Counters)
    trusted_start: np.ndarray | None = None
    arm_window: tuple[np.ndarray, np.ndarray] | None = None
    node_ok: object | None = None  # roadmap.JointBox the returned roadmap path must keep to (None: any node)
    abandon: object | None = None  # a threading.Event: set, the query is expired at once (the node shuts down)
    rejected_goals: set = field(default_factory=set)  # roadmap node ids whose view the exact verifier rejected

    @staticmethod
    def make(world: World, start: np.ndarray, target: Sphere, alpha: float, rng: np.random.Generator,
             deadline: float, occluder=None, abandon=None, **goal_fields) -> "Query":
        """A query from ``start`` for ``target`` at ``alpha``; the start is trusted when only the fast tier calls
        it colliding. ``occluder``: what hides the target (default the world's; the session passes one without the
        target's own objects). ``goal_fields`` override ``GoalTest``'s margins."""
        start = np.asarray(start, dtype=np.float64)
        goal = GoalTest(target, float(alpha), world.fov, world.occluder if occluder is None else occluder,
                        **goal_fields)
        return Query(world, goal, start, rng, deadline, trusted_start=_trusted(world, start), abandon=abandon)

    def from_start(self, start: np.ndarray, arm_window=None, node_ok=None) -> "Query":
        """The same query (goal, generator, deadline, counters, rejected goals) from another start."""
        start = np.asarray(start, dtype=np.float64)
        return Query(self.world, self.goal, start, self.rng, self.deadline, self.counters, _trusted(self.world, start),
                     arm_window, node_ok, self.abandon, self.rejected_goals)

    @cached_property
    def confined(self) -> bool:
        """True when ``node_ok`` excludes the start's stow twin (a shoulder lift near -2 pi): the start's sheet is
        cut off from the stow pose's, where most of a roadmap lives, so the roadmap's components (joined through
        nodes outside the box) say little about what the start can reach."""
        if self.node_ok is None:
            return False
        twin = self.world.retracted(self.start)
        return twin is None or not bool(self.node_ok(twin[None])[0])

    # ----- shortcuts to the world and the goal ------------------------------------------------------------------
    @property
    def robot(self):
        return self.world.robot

    @property
    def target(self) -> Sphere:
        return self.goal.target

    @property
    def alpha(self) -> float:
        return self.goal.alpha

    # ----- time --------------------------------------------------------------------------------------------------
    def expired(self) -> bool:
        return time.perf_counter() >= self.deadline or (self.abandon is not None and self.abandon.is_set())

    # ----- checks, counted -----------------------------------------------------------------------------------------
    def valid(self, q: np.ndarray) -> bool:
        self.counters.state_checks += 1
        return bool(self.world.fast.state_valid(q))

    def valid_many(self, qs: np.ndarray) -> np.ndarray:
        self.counters.state_checks += len(qs)
        return self.world.fast.states_valid(qs)

    def edge_valid(self, a: np.ndarray, b: np.ndarray) -> bool:
        self.counters.edge_checks += 1
        world = self.world
        if world.fast.edge_valid(a, b, world.edge_resolution):
            return True
        if self.trusted_start is not None and (np.array_equal(a, self.trusted_start)
                                               or np.array_equal(b, self.trusted_start)):
            return bool(world.exact.edge_valid(a, b, world.edge_resolution))
        return False

    # ----- the goal test, counted ----------------------------------------------------------------------------------
    def seeing_beams(self, apexes: np.ndarray, axes: np.ndarray, limit: int,
                     prefilter_margin: float | None = None) -> np.ndarray:
        """``GoalTest.seeing_beams``: indices of the first ``limit`` placed beams that see the target."""
        self.counters.fov_checks += len(np.asarray(apexes).reshape(-1, 3)) if limit > 0 else 0
        misses = self.counters.near_misses
        found = self.goal.seeing_beams(apexes, axes, limit, prefilter_margin, near_misses=misses)
        del misses[:-NEAR_MISSES_KEPT]
        self.counters.seeing_beams += len(found)
        return found

    def best_near_miss(self) -> float | None:
        """The largest exact visible fraction among the kept near misses (None: no beam passed the cheap filter).
        Costs one exact test per kept beam: for a failure's message, not for the search."""
        misses = self.counters.near_misses
        if not misses:
            return None
        return max(self.goal.exact_fraction(Cone(apex, axis, self.goal.fov)) for apex, axis in misses)

    def seeing(self, states: np.ndarray, limit: int) -> np.ndarray:
        """Indices (ascending) of the first ``limit`` states whose FK beams see the target (one FK batch)."""
        states = np.asarray(states, dtype=np.float64).reshape(-1, self.robot.dof)
        if len(states) == 0 or limit <= 0:
            return np.zeros(0, dtype=np.int64)
        apexes, axes = self.world.beams(states)
        return self.seeing_beams(apexes, axes, limit)

    def sees(self, q: np.ndarray) -> bool:
        """Goal acceptance of one state."""
        return len(self.seeing(np.asarray(q, dtype=np.float64)[None], 1)) == 1

    def beam_sees(self, apex: np.ndarray, axis: np.ndarray) -> bool:
        """``sees`` for a beam placed at ``apex`` along ``axis``: the cone is symmetric about its axis, so every IK
        solution of that flashlight position and direction (any roll, any base) has this one cone."""
        return len(self.seeing_beams(apex, axis, 1)) == 1

    def fraction(self, q: np.ndarray) -> float:
        """The paper's alpha-relaxed score of one state (100 points)."""
        self.counters.fov_checks += 1
        return self.goal.fraction(self.world.beam(q))


def _trusted(world: World, start: np.ndarray) -> np.ndarray | None:
    """The start itself when only the fast tier calls it colliding (the session checked it on the meshes)."""
    return None if world.fast.state_valid(start) else start.copy()
