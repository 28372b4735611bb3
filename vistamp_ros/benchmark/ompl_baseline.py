"""OMPL without the paper: what a competent OMPL user writes for a visibility goal (ompl 2.0.1, Python bindings).

Everything within the same time cap as our planners (goal sampling, RRTConnect, OMPL's path simplifier, the exact
verification), on the same checkers:

1. **Goals drawn while the trees grow.** A ``GoalSampleableRegion`` whose ``sampleGoal`` makes one bounded
   attempt per call (`RejectionGoalSampler`): ``apex_batch`` candidate apexes at distance ``[d_lo, range]`` from
   the target centre, ``d_lo = max(r + 0.05, 0.7 r / tan(theta))`` (closer than ~0.75 r / tan(theta) the beam
   cannot cover 75 % of the ball), beam axis towards the centre. Mobile robot: uniform around the target, kept in
   the arm's height band (``world.reach``); fixed robot: the apexes of random configurations (the reachable
   places). The first candidate whose aimed beam passes our goal test (``Query.seeing_beams``, accepting at
   alpha + 0.02 like our planners) is solved by ``ik_flashlight`` (12 sampled bases, 4 rolls); one valid
   solution at random becomes the goal. Mobile robot: only solutions whose base lies where the base can drive to
   from the start (`base_reach.DrivableBases`: a flood fill of the base's free cells, as a navigation costmap gives) - a
   goal behind a wall the base cannot get around is never drawn. A wound start is searched as the session
   searches ours (`planning.unwinding`): from its copy in the stow pose's winding, inside the box whose shifted
   states are within the limits (the OMPL space's bounds), goals' IK wrapped into its window, the path shifted
   back. A failed attempt returns a state outside the
   bounds, which OMPL's ``PlannerInputStates`` discards; RRTConnect asks for a new goal whenever it has sampled
   fewer than half its goal tree's size, so sampling and growth interleave (no up-front sampling phase).
   (``GoalLazySamples`` cannot be used from these bindings: ``solve()`` holds the interpreter lock, so its
   sampling thread never runs and ``stopSampling`` hangs - measured.)
2. **RRTConnect** in joint-weighted coordinates ``y = w * q`` (OMPL's Euclidean metric is our C-space metric);
   states by the ``FastChecker`` (``Query.valid``), motions by a Python ``MotionValidator`` calling
   ``Query.edge_valid`` (bisection at 0.01, the paper's resolution, like every planner here). Range: OMPL's
   default (0.2 x the space's extent) unless given (``ompl_rrtconnect~R``; docs/results/ompl_peers measures 4).
3. ``PathSimplifier.simplify`` for at most min(1 s, half the remaining time), then ``verify_plan`` with the exact
   checker (the unsimplified path when a shortcut grazed), as ``PlanningSession`` does.

OMPL's RNG is seeded once per process (``ompl.util.RNG.setSeed``, with the first plan's seed: the bindings allow it
only before OMPL's first random number), our goal sampling per trial by ``np.random.default_rng(seed)``. Timed
termination still makes runs differ where the trees' sizes at the deadline differ.
"""

from __future__ import annotations

import time

import numpy as np

from vistamp_ros.geometry.primitives import Sphere
from vistamp_ros.planning.base_reach import DrivableBases
from vistamp_ros.planning.problem import PlanResult
from vistamp_ros.planning.query import Query
from vistamp_ros.planning.shortcut import path_length
from vistamp_ros.planning.status import Status
from vistamp_ros.planning.unwinding import unwinding
from vistamp_ros.planning.verify import verify_plan
from vistamp_ros.robot.ik import ik_flashlight

NAME = "ompl_rrtconnect"
_SEEDED: list[int] = []  # the process's OMPL seed, once set (OMPL's RNG is process-wide)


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


class RejectionGoalSampler:
    """One bounded goal attempt per call (see the module docstring); counts attempts and goals."""

    def __init__(self, query: Query, apex_batch: int = 8):
        self.query, self.apex_batch = query, apex_batch
        world, target = query.world, query.target
        self.d_lo = min(world.fov.range, max(target.radius + 0.05, 0.7 * target.radius / np.tan(world.fov.half_angle)))
        self.base_ok = DrivableBases(query) if world.robot.n_base else None
        self.calls = self.goals = 0

    def _apexes(self) -> np.ndarray:
        query, world = self.query, self.query.world
        c, rng, n = query.target.center, query.rng, self.apex_batch
        if world.robot.n_base:  # around the target; the IK samples the base
            u = rng.normal(size=(n, 3))
            p = c + rng.uniform(self.d_lo, world.fov.range, (n, 1)) * u / np.linalg.norm(u, axis=1, keepdims=True)
            return p[world.reach.contains(p)]
        apexes, _ = world.beams(world.sample(rng, n))  # fixed base: apexes of random configurations
        d = np.linalg.norm(apexes - c, axis=1)
        return apexes[(d >= self.d_lo) & (d <= world.fov.range)]

    def attempt(self) -> np.ndarray | None:
        query, robot = self.query, self.query.robot
        self.calls += 1
        apexes = self._apexes()
        if len(apexes) == 0:
            return None
        axes = query.target.center - apexes
        axes /= np.linalg.norm(axes, axis=1, keepdims=True)
        seeing = query.seeing_beams(apexes, axes, 1)  # one cone per apex: any roll and base gives the same beam
        if len(seeing) == 0:
            return None
        k = int(seeing[0])
        query.counters.ik_calls += 1
        # the lift's IK budget (12 bases, 4 rolls, one 2 pi variant): every solution of an apex has the same cone,
        # and all variants (the default) cost ~10^4 state checks per call without adding a view
        sols = ik_flashlight(robot, apexes[k], axes[k], query.rng, n_base_samples=12, n_roll=4, variants="one",
                             base_filter=self.base_ok, arm_limits=query.arm_window)
        if len(sols):
            sols = sols[query.valid_many(sols)]
        if len(sols) == 0:
            return None
        self.goals += 1
        return sols[query.rng.integers(len(sols))]


class OMPLRRTConnect:
    """RRTConnect on the checkers of a ``PlanningSession`` with lazily drawn goals (``plan`` mirrors the session's);
    ``new_goal_sampler`` is the one thing the peers differ in."""

    name = NAME

    def __init__(self, session, range_: float | None = None):
        self.session = session
        self.world = session.world
        self.robot = session.robot
        self.range = range_
        self.w = np.asarray(self.robot.joint_weights, dtype=np.float64)

    def new_goal_sampler(self, query: Query):
        return RejectionGoalSampler(query)

    # ----- OMPL --------------------------------------------------------------------------------------------------
    def _space(self, ob, box=None):
        lo, hi = self.world.sample_lower, self.world.sample_upper
        if box is not None:
            lo, hi = np.maximum(lo, box.lo), np.minimum(hi, box.hi)
        lo, hi = self.w * lo, self.w * hi
        space = ob.RealVectorStateSpace(self.robot.dof)
        bounds = ob.RealVectorBounds(self.robot.dof)
        for i in range(self.robot.dof):
            bounds.setLow(i, float(lo[i]))
            bounds.setHigh(i, float(hi[i]))
        space.setBounds(bounds)
        return space

    def space_information(self, query: Query):
        """(SpaceInformation, its MotionValidator) of the weighted joint space: states by ``query.valid`` (the
        trusted start too), motions by ``query.edge_valid``. The validator is returned to keep it alive."""
        ob, _ = _ompl()
        dof, w, trusted = self.robot.dof, self.w, query.trusted_start

        def state_ok(s) -> bool:
            q = np.asarray(s[0:dof]) / w
            return query.valid(q) or (trusted is not None and np.allclose(q, trusted, atol=1e-12))

        class EdgeValidator(ob.MotionValidator):
            def checkMotion(self, s1, s2):  # noqa: N802 (OMPL's name)
                return query.edge_valid(np.asarray(s1[0:dof]) / w, np.asarray(s2[0:dof]) / w)

        si = ob.SpaceInformation(self._space(ob, query.node_ok))
        si.setStateValidityChecker(state_ok)
        mv = EdgeValidator(si)
        si.setMotionValidator(mv)
        si.setup()
        return si, mv

    def _to_array(self, path) -> np.ndarray:
        dof = self.robot.dof
        return np.array([path.getState(i)[0:dof] for i in range(path.getStateCount())]) / self.w

    # ----- a query -----------------------------------------------------------------------------------------------
    def plan(self, start_q, target: Sphere, alpha: float, time_limit: float, seed: int = 0) -> PlanResult:
        ob, og = _ompl()
        t0 = time.perf_counter()
        dof, world, options, w = self.robot.dof, self.world, self.session.options, self.w
        stats = {"ompl_seed": seed_ompl(seed)}
        start = self.robot.clamp(np.asarray(start_q, dtype=np.float64))
        reserve = min(options.reserve_max, options.reserve_share * time_limit)
        deadline, hard = t0 + time_limit - reserve, t0 + time_limit
        unwind = unwinding(self.robot, start)
        offset = np.zeros(dof) if unwind is None else unwind.offset
        query = Query.make(world, start - offset, target, alpha, np.random.default_rng(seed), deadline)
        if unwind is not None:
            query = query.from_start(start - offset, arm_window=unwind.arm_window, node_ok=unwind.box)
        ts = time.perf_counter()
        sampler = self.new_goal_sampler(query)
        sampling = [time.perf_counter() - ts]  # goal-sampling time: the sampler's set-up and every attempt
        outside = (w * world.sample_upper + 1.0).tolist()  # a state OMPL discards (out of bounds)
        sampled = []
        si, _validator = self.space_information(query)

        class Goals(ob.GoalSampleableRegion):
            def sampleGoal(self, state):  # noqa: N802
                ta = time.perf_counter()
                goal = None if ta > deadline else sampler.attempt()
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
        s0[0:dof] = (w * (start - offset)).tolist()
        pdef.addStartState(s0)
        pdef.setGoal(Goals(si))
        planner = og.RRTConnect(si)
        if self.range is not None:
            planner.setRange(float(self.range))
        planner.setProblemDefinition(pdef)
        planner.setup()

        def done(status, message, path=None, fraction=float("nan")) -> PlanResult:
            stats.update(goal_attempts=sampler.calls, goals_found=sampler.goals, range=planner.getRange(),
                         time_goal_sampling=sampling[0])
            stats.update({k: v for k, v in query.counters.as_dict().items() if k not in stats})
            if path is None:
                res = PlanResult.failure(status, message, dof, **stats)
            else:
                stats["path_length"] = path_length(path, self.robot.joint_weights)
                res = PlanResult(status=status, message=message, path=path, goal=path[-1].copy(),
                                 visible_fraction=fraction, stats=stats)
            res.planning_time = time.perf_counter() - t0
            return res

        ts = time.perf_counter()
        status = planner.solve(ob.timedPlannerTerminationCondition(max(0.0, deadline - time.perf_counter())))
        stats["time_search"] = time.perf_counter() - ts
        if status.getStatus() != ob.PlannerStatus.EXACT_SOLUTION:
            return done(Status.TIMED_OUT, f"RRTConnect found no path to any of {sampler.goals} goals "
                                          f"({sampler.calls} goal attempts)")
        path = pdef.getSolutionPath()
        raw = self._to_array(path) + offset
        ts = time.perf_counter()
        og.PathSimplifier(si).simplify(path, max(0.0, min(1.0, 0.5 * (hard - ts))), False)
        stats["time_shortcut"] = time.perf_counter() - ts
        q = self._to_array(path) + offset
        q[0] = raw[0] = start
        stats["unwound_joints"] = int(np.count_nonzero(offset))
        tv = time.perf_counter()
        verdict = verify_plan(self.robot, world.scene, world.exact, q, target, alpha, world.fov,
                              options.verify_resolution)
        if not verdict.ok:  # as PlanningSession does: the unshortened path may pass where a shortcut grazed
            raw_verdict = verify_plan(self.robot, world.scene, world.exact, raw, target, alpha, world.fov,
                                      options.verify_resolution)
            if raw_verdict.ok:
                q, verdict = raw, raw_verdict
        stats["time_verify"] = time.perf_counter() - tv
        if not verdict.ok:
            return done(Status.INVALID_MOTION_PLAN, f"the plan failed independent verification: {verdict.message}")
        return done(Status.SUCCESS, verdict.message, q, verdict.visible_fraction)
