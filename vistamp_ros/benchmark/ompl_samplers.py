"""OMPL's RRTConnect fed by our goal samplers (issue 22's "OMPL with our samplers"; ompl 2.0.1, Python bindings).

It isolates the search: the goals come from the same samplers as FOV-PRM's first goal step, drawn while the trees
grow, and everything else is `ompl_baseline.OMPLRRTConnect`'s (weighted joint space, the ``FastChecker`` states,
``Query.edge_valid`` motions, OMPL's path simplifier, the exact verification).

Goals. A ``GoalSampleableRegion`` whose ``sampleGoal`` makes one bounded attempt per call: the first call runs
FOV-RRT's goal step at the start (the line-of-sight oracle on the start's glance points, then VisIK seeded by the
start: `fov_prm.start_goal`); each later call lifts one VI-tree goal position (`vi_tree.sample_goal_positions`,
`lift.lift_positions` with one position). Goals are accepted at alpha + 0.02 like our planners'. A failed attempt
returns a state outside the bounds, which OMPL's ``PlannerInputStates`` discards; RRTConnect asks for a new goal
whenever fewer goals were sampled than half its goal tree's size, so sampling and growth interleave. (OMPL's
``GoalLazySamples`` cannot be used from these bindings: ``solve()`` holds the interpreter lock, so its sampling
thread never runs.)

Range: OMPL's default (0.2 x the extent of the weighted space) unless ``range`` is given.
"""

from __future__ import annotations

import time

import numpy as np

from vistamp_ros.benchmark.ompl_baseline import OMPLRRTConnect, _ompl
from vistamp_ros.geometry.primitives import Sphere
from vistamp_ros.planning.algorithms.fov_prm import FOVPRMOptions, start_goal
from vistamp_ros.planning.algorithms.vi_tree import query as vi_query, sample_goal_positions
from vistamp_ros.planning.lift import LiftOptions, lift_positions
from vistamp_ros.planning.problem import PlanResult
from vistamp_ros.planning.query import Query
from vistamp_ros.planning.status import Status
from vistamp_ros.planning.verify import verify_plan

NAME = "ompl_ours"


class OurGoalSampler:
    """One bounded goal attempt per call (see the module docstring); counts its attempts and goals."""

    def __init__(self, query: Query, session, options: FOVPRMOptions = FOVPRMOptions()):
        self.query, self.session, self.options = query, session, options
        self.tree = session.vi_tree()
        self.tree_query = vi_query(self.tree, query.target)
        self.calls = self.goals = 0

    def attempt(self) -> np.ndarray | None:
        query, world = self.query, self.query.world
        self.calls += 1
        if self.calls == 1 and self.options.start_goal is not None:
            goal = start_goal(query, self.options.start_goal)
            if goal is not None:
                self.goals += 1
                return goal
        target, reach = query.target, world.reach
        positions = sample_goal_positions(self.tree, target, 1, query.rng, world.fov.range, solids=world.solids,
                                          z_range=(reach.z_min, reach.z_max),
                                          min_distance=target.radius / np.sin(world.fov.half_angle),
                                          result=self.tree_query)
        goals = lift_positions(query, positions, LiftOptions(goals_per_position=1, stop_after_goals=1))
        if len(goals):
            self.goals += 1
            return goals[0]
        return None


class OMPLWithOurSamplers(OMPLRRTConnect):
    """``plan`` as `OMPLRRTConnect.plan`, the goals drawn lazily from `OurGoalSampler`."""

    def __init__(self, session, range_: float | None = None):
        super().__init__(session)
        self.range = range_

    def plan(self, start_q, target: Sphere, alpha: float, time_limit: float, seed: int = 0) -> PlanResult:
        ob, og = _ompl()
        from ompl import util as ou

        ou.setLogLevel(ou.LOG_ERROR)  # every failed goal attempt is a "skipping invalid goal state" warning
        t0 = time.perf_counter()
        dof, world, options, w = self.robot.dof, self.world, self.session.options, self.w
        start = self.robot.clamp(np.asarray(start_q, dtype=np.float64))
        reserve = min(options.reserve_max, options.reserve_share * time_limit)
        deadline, hard = t0 + time_limit - reserve, t0 + time_limit
        query = Query.make(world, start, target, alpha, np.random.default_rng(seed), deadline)
        sampler = OurGoalSampler(query, self.session)
        outside = (w * world.sample_upper + 1.0).tolist()  # a state OMPL discards (out of bounds)
        sampled = []
        si, _validator = self.space_information(query)

        class Goals(ob.GoalSampleableRegion):
            def sampleGoal(self, state):  # noqa: N802
                goal = None if time.perf_counter() > deadline else sampler.attempt()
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
        s0[0:dof] = (w * start).tolist()
        pdef.addStartState(s0)
        pdef.setGoal(Goals(si))
        planner = og.RRTConnect(si)
        if self.range is not None:
            planner.setRange(float(self.range))
        planner.setProblemDefinition(pdef)
        planner.setup()
        stats = {"goal_attempts": 0, "goals_found": 0}

        def done(status, message, path=None, fraction=float("nan")) -> PlanResult:
            stats.update(goal_attempts=sampler.calls, goals_found=sampler.goals, range=planner.getRange())
            stats.update({k: v for k, v in query.counters.as_dict().items() if k not in stats})
            res = (PlanResult.failure(status, message, dof, **stats) if path is None else
                   PlanResult(status=status, message=message, path=path, goal=path[-1].copy(),
                              visible_fraction=fraction, stats=stats))
            res.planning_time = time.perf_counter() - t0
            return res

        ts = time.perf_counter()
        status = planner.solve(ob.timedPlannerTerminationCondition(max(0.0, deadline - time.perf_counter())))
        stats["time_search"] = time.perf_counter() - ts
        if status.getStatus() != ob.PlannerStatus.EXACT_SOLUTION:
            return done(Status.TIMED_OUT, f"RRTConnect found no path to any of {sampler.goals} goals "
                                          f"({sampler.calls} goal attempts)")
        path = pdef.getSolutionPath()
        raw = self._to_array(path)
        ts = time.perf_counter()
        og.PathSimplifier(si).simplify(path, max(0.0, min(1.0, 0.5 * (hard - ts))), False)
        stats["time_shortcut"] = time.perf_counter() - ts
        q = self._to_array(path)
        q[0] = raw[0] = start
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
