"""The OMPL peers: OMPL's RRTConnect (ompl 2.0.1, Python bindings) with goals drawn while its trees grow.

Issue 22's competent use of OMPL, as planners of the registry (so the node serves them and the benchmark runs
them through the same ``PlanningSession`` as ours: the same unwinding of wound starts, our shortcut, the exact
verification, the search again when the verifier rejects a plan):

* the space is the joint space in weighted coordinates ``y = w * q`` (OMPL's Euclidean metric is our C-space
  metric), bounded by the limits, or by the query's joint box (``query.node_ok``) for a wound start;
* states by the ``FastChecker`` (``Query.valid``, the trusted start too), motions by a Python ``MotionValidator``
  calling ``Query.edge_valid`` (bisection at 0.01, the paper's resolution, like every planner here);
* goals from a ``GoalSampleableRegion`` whose ``sampleGoal`` makes one bounded attempt of the peer's sampler
  (`ompl_goals`). A failed attempt returns a state outside the bounds, which OMPL's ``PlannerInputStates``
  discards; RRTConnect asks for a new goal whenever it has sampled fewer than half its goal tree's size, so
  sampling and growth interleave (no up-front sampling phase, no time floor). (``GoalLazySamples`` cannot be used
  from these bindings: ``solve()`` holds the interpreter lock, so its sampling thread never runs and
  ``stopSampling`` hangs - measured.)
* RRTConnect's range from ``OMPLOptions`` (docs/results/ompl_peers measures 4 values per peer).

OMPL's RNG is process-wide and the bindings let it be seeded only before its first random number: the first
search of a process seeds it from the query's generator (later ones keep that seed, reported as ``ompl_seed``).
Our goal sampling uses the query's generator. Timed termination still makes runs differ where the trees' sizes at
the deadline differ.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from vistamp_ros.planning.outcome import SearchOutcome
from vistamp_ros.planning.query import Query

_SEEDED: list[int] = []  # the process's OMPL seed, once set


@dataclass(frozen=True)
class OMPLOptions:
    # RRTConnect's range (weighted joint units); None: OMPL's default (0.2 x the space's extent, 4.8 on the mobile
    # robot). Defaults per peer in SessionOptions: docs/results/ompl_peers (ompl_rrtconnect 1.5, ompl_ours 0.75).
    range: float | None = None


def _ompl():
    from ompl import base as ob, geometric as og, util as ou

    ou.setLogLevel(ou.LOG_ERROR)  # every failed goal attempt would be a "skipping invalid goal state" warning
    return ob, og


def seed_ompl(seed: int) -> int:
    """Seed OMPL's process-wide RNG the first time (later calls keep the first seed); the seed in use."""
    if not _SEEDED:
        from ompl import util as ou

        ou.RNG.setSeed(int(seed) & 0x7FFF_FFFF or 1)  # OMPL takes a positive 32-bit seed
        _SEEDED.append(int(ou.RNG.getSeed()))
    return _SEEDED[0]


def _space(ob, query: Query, w: np.ndarray):
    world, box = query.world, query.node_ok
    lo, hi = world.sample_lower, world.sample_upper
    if box is not None:
        lo, hi = np.maximum(lo, box.lo), np.minimum(hi, box.hi)
    space = ob.RealVectorStateSpace(len(w))
    bounds = ob.RealVectorBounds(len(w))
    for i, (a, b) in enumerate(zip(w * lo, w * hi)):
        bounds.setLow(i, float(a))
        bounds.setHigh(i, float(b))
    space.setBounds(bounds)
    return space


def space_information(query: Query, w: np.ndarray):
    """(SpaceInformation, its MotionValidator) of the weighted joint space (module docstring). The validator is
    returned to keep the Python object alive while OMPL holds it."""
    ob, _ = _ompl()
    dof, trusted = len(w), query.trusted_start

    def state_ok(s) -> bool:
        q = np.asarray(s[0:dof]) / w
        return query.valid(q) or (trusted is not None and np.allclose(q, trusted, atol=1e-12))

    class EdgeValidator(ob.MotionValidator):
        def checkMotion(self, s1, s2):  # noqa: N802 (OMPL's name)
            return query.edge_valid(np.asarray(s1[0:dof]) / w, np.asarray(s2[0:dof]) / w)

    si = ob.SpaceInformation(_space(ob, query, w))
    si.setStateValidityChecker(state_ok)
    mv = EdgeValidator(si)
    si.setMotionValidator(mv)
    si.setup()
    return si, mv


def plan_ompl_rrtconnect(query: Query, sampler, options: OMPLOptions = OMPLOptions()) -> SearchOutcome:
    """RRTConnect from ``query.start`` to the goals ``sampler.attempt()`` draws, until ``query.deadline``."""
    ob, og = _ompl()
    robot = query.robot
    dof, w = robot.dof, np.asarray(robot.joint_weights, dtype=np.float64)
    stats = {"ompl_seed": seed_ompl(int(query.rng.integers(1, 2 ** 31)))}
    si, _validator = space_information(query, w)
    sampling = [0.0]
    outside = (w * query.world.sample_upper + 1.0).tolist()  # a state OMPL discards (out of bounds)
    sampled: list[np.ndarray] = []

    class Goals(ob.GoalSampleableRegion):
        def sampleGoal(self, state):  # noqa: N802
            ta = time.perf_counter()
            goal = None if query.expired() else sampler.attempt()
            sampling[0] += time.perf_counter() - ta
            values = outside if goal is None else (w * goal).tolist()
            if goal is not None:
                sampled.append(goal)
            for i in range(dof):
                state[i] = values[i]

        def maxSampleCount(self):  # noqa: N802 - unbounded: one more attempt is always allowed
            return 1 << 30

        def distanceGoal(self, state):  # noqa: N802 - 0 at a sampled goal
            q = np.asarray(state[0:dof]) / w
            return 0.0 if any(np.allclose(q, g, atol=1e-9) for g in sampled) else float("inf")

    pdef = ob.ProblemDefinition(si)
    s0 = si.allocState()
    s0[0:dof] = (w * query.start).tolist()
    pdef.addStartState(s0)
    pdef.setGoal(Goals(si))
    planner = og.RRTConnect(si)
    if options.range is not None:
        planner.setRange(float(options.range))
    planner.setProblemDefinition(pdef)
    planner.setup()
    ts = time.perf_counter()
    status = planner.solve(ob.timedPlannerTerminationCondition(max(0.0, query.deadline - ts)))
    query.counters.add_time("goal_sampling", sampling[0])
    query.counters.goals_found += sampler.goals
    stats.update(time_search=time.perf_counter() - ts, goal_attempts=sampler.calls, goal_states=sampler.goals,
                 range=planner.getRange())
    if status.getStatus() != ob.PlannerStatus.EXACT_SOLUTION:
        return SearchOutcome.timed_out(f"RRTConnect found no path to any of {sampler.goals} goals "
                                       f"({sampler.calls} goal attempts)", **stats)
    path = pdef.getSolutionPath()
    q = np.array([path.getState(i)[0:dof] for i in range(path.getStateCount())]) / w
    q[0] = query.start
    return SearchOutcome.found(q, **stats)
