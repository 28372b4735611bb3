"""The alternative a user would pick: sample visibility goals by IK, then OMPL's RRTConnect (ompl 2.0.1, Python).

For each trial, within the same time cap as our planners (everything counts: goal sampling, RRTConnect, OMPL's
path simplifier, the exact verification):

1. **Goals by rejection sampling.** Apex positions at distance ``[d_lo, range]`` from the target centre,
   ``d_lo = max(r + 0.05, 0.7 r / tan(theta))`` (closer than ~0.75 r / tan(theta) the beam cannot cover 75 % of the
   ball), beam axis towards the centre. Mobile robot: uniform in direction and distance around the target, skipping
   apexes outside the arm's height band (``world.reach``); fixed robot: the apex of a random configuration (the
   only reachable places), kept when within that distance range; the beam is tested with our planners' goal test
   (``GoalTest.seeing_beams``: the 100-point alpha test, then the dense exact one, both stopping once the answer
   is known), but accepting at alpha itself (``accept_margin = 0``, where our planners accept at alpha + 0.02) -
   once per apex, as the cone does not depend on the roll or the base; ``ik_flashlight`` then gives all joint
   solutions (sampled base poses and rolls) and one of those valid for the same ``FastChecker`` (random) becomes a
   goal. Sampling stops after ``max_goals`` goals or
   ``goal_share`` of the budget (if it has at least one goal).
2. **RRTConnect** from the start to all those goals (``ob.GoalStates``; RRTConnect grows a tree from each), in
   joint-weighted coordinates ``y = w * q`` so that OMPL's Euclidean metric is our C-space metric; states checked
   by the ``FastChecker``, motions by a Python ``MotionValidator`` calling ``Query.edge_valid`` (bisection at 0.01,
   the paper's resolution, like every planner here). OMPL's default range (0.2 x the space's extent).
3. ``PathSimplifier.simplify`` for at most min(1 s, half the remaining time), then ``verify_plan`` with the exact
   checker - the same verification as ``PlanningSession``.

OMPL's own RNG is not seeded (its process-wide ``ompl.util.RNG.setSeed`` exists in these bindings, but acts only
before OMPL's first random number in the process, so one seed per worker, not per trial); our goal sampling uses
``np.random.default_rng(seed)``.
"""

from __future__ import annotations

import time

import numpy as np

from vistamp_ros.geometry.primitives import Sphere
from vistamp_ros.planning.problem import PlanResult
from vistamp_ros.planning.query import Query
from vistamp_ros.planning.shortcut import path_length
from vistamp_ros.planning.status import Status
from vistamp_ros.planning.verify import verify_plan
from vistamp_ros.robot.ik import ik_flashlight

NAME = "ompl_rrtconnect"


def _ompl():
    from ompl import base as ob, geometric as og, util as ou

    ou.setLogLevel(ou.LOG_WARN)
    return ob, og


class OMPLRRTConnect:
    """Goal sampling + OMPL RRTConnect on the checkers of a ``PlanningSession`` (``plan`` mirrors its signature)."""

    def __init__(self, session, max_goals: int = 8, goal_share: float = 0.25, apex_batch: int = 4):
        self.session = session
        self.world = session.world
        self.robot = session.robot
        self.max_goals = max_goals
        self.goal_share = goal_share
        self.apex_batch = apex_batch
        self.w = np.asarray(self.robot.joint_weights, dtype=np.float64)

    # ----- goals -------------------------------------------------------------------------------------------------
    def _apex(self, target: Sphere, d_lo: float, rng: np.random.Generator) -> np.ndarray | None:
        """One candidate apex within [d_lo, range] of the target centre, or None (rejected)."""
        fov, c = self.world.fov, target.center
        if self.robot.n_base:  # around the target; the IK samples the base
            u = rng.normal(size=3)
            apex = c + rng.uniform(d_lo, fov.range) * u / np.linalg.norm(u)
            return apex if bool(self.world.reach.contains(apex[None])[0]) else None
        # fixed base: the apex of a random configuration (reachable by construction)
        apex = self.world.beam(self.world.sample(rng, 1)[0]).apex
        d = np.linalg.norm(apex - c)
        return apex if d_lo <= d <= fov.range else None

    def sample_goals(self, query: Query, soft_deadline: float, hard_deadline: float,
                     stats: dict) -> list[np.ndarray]:
        """Visibility goals by rejection sampling (see the module docstring)."""
        target, rng = query.target, query.rng
        fov, r = self.world.fov, target.radius
        d_lo = min(fov.range, max(r + 0.05, 0.7 * r / np.tan(fov.half_angle)))
        goals: list[np.ndarray] = []
        while len(goals) < self.max_goals:
            now = time.perf_counter()
            if now > hard_deadline or (goals and now > soft_deadline):
                break
            stats["apex_samples"] += 1
            apex = self._apex(target, d_lo, rng)
            if apex is None:
                continue
            axis = (target.center - apex) / np.linalg.norm(target.center - apex)
            # The beam is symmetric about its axis: every IK solution (any roll, any base) of this apex and axis
            # has the same cone, so the visibility test is done once per apex, before the IK.
            if not query.beam_sees(apex, axis):
                continue
            sols = ik_flashlight(self.robot, apex, axis, rng)
            stats["ik_calls"] += 1
            if len(sols):
                sols = sols[query.valid_many(sols)]
            if len(sols):
                goals.append(sols[rng.integers(len(sols))])
        return goals

    # ----- OMPL --------------------------------------------------------------------------------------------------
    def _space(self, ob):
        lo, hi = self.w * self.world.sample_lower, self.w * self.world.sample_upper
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

        si = ob.SpaceInformation(self._space(ob))
        si.setStateValidityChecker(state_ok)
        mv = EdgeValidator(si)
        si.setMotionValidator(mv)
        si.setup()
        return si, mv

    def _connect(self, query: Query, goals: list[np.ndarray], deadline: float):
        """RRTConnect start -> any goal; the path (K, dof) or None."""
        ob, og = _ompl()
        dof, w, start = self.robot.dof, self.w, query.start
        si, mv = self.space_information(query)
        pdef = ob.ProblemDefinition(si)
        s0 = si.allocState()
        s0[0:dof] = (w * start).tolist()
        pdef.addStartState(s0)
        goal = ob.GoalStates(si)
        for g in goals:
            st = si.allocState()
            st[0:dof] = (w * g).tolist()
            goal.addState(st)
        pdef.setGoal(goal)
        planner = og.RRTConnect(si)
        planner.setProblemDefinition(pdef)
        planner.setup()
        status = planner.solve(ob.timedPlannerTerminationCondition(max(0.0, deadline - time.perf_counter())))
        if status.getStatus() != ob.PlannerStatus.EXACT_SOLUTION:
            return None, None
        return pdef.getSolutionPath(), (si, og, mv)

    def _to_array(self, path) -> np.ndarray:
        dof = self.robot.dof
        return np.array([path.getState(i)[0:dof] for i in range(path.getStateCount())]) / self.w

    # ----- a query -----------------------------------------------------------------------------------------------
    def plan(self, start_q, target: Sphere, alpha: float, time_limit: float, seed: int = 0) -> PlanResult:
        t0 = time.perf_counter()
        dof, world, options = self.robot.dof, self.world, self.session.options
        start = self.robot.clamp(np.asarray(start_q, dtype=np.float64))
        reserve = min(options.reserve_max, options.reserve_share * time_limit)
        deadline, hard = t0 + time_limit - reserve, t0 + time_limit
        query = Query.make(world, start, target, alpha, np.random.default_rng(seed), deadline, accept_margin=0.0)
        stats = {"apex_samples": 0, "ik_calls": 0}

        def done(status, message, path=None, fraction=float("nan")) -> PlanResult:
            stats.update({k: v for k, v in query.counters.as_dict().items() if k not in stats})
            if path is None:
                res = PlanResult.failure(status, message, dof, **stats)
            else:
                stats["path_length"] = path_length(path, self.robot.joint_weights)
                res = PlanResult(status=status, message=message, path=path, goal=path[-1].copy(),
                                 visible_fraction=fraction, stats=stats)
            res.planning_time = time.perf_counter() - t0
            return res

        goals = self.sample_goals(query, t0 + self.goal_share * time_limit, deadline, stats)
        stats["time_goal_sampling"] = time.perf_counter() - t0
        stats["goals_found"] = len(goals)
        if not goals:
            return done(Status.TIMED_OUT, "no visibility goal found by IK rejection sampling")
        ts = time.perf_counter()
        path, handles = self._connect(query, goals, deadline)
        stats["time_search"] = time.perf_counter() - ts
        if path is None:
            return done(Status.TIMED_OUT, f"RRTConnect found no path to any of {len(goals)} goals")
        ts = time.perf_counter()
        si, og, _mv = handles
        og.PathSimplifier(si).simplify(path, max(0.0, min(1.0, 0.5 * (hard - ts))), False)
        stats["time_shortcut"] = time.perf_counter() - ts
        q = self._to_array(path)
        q[0] = start
        tv = time.perf_counter()
        verdict = verify_plan(self.robot, world.scene, world.exact, q, target, alpha, world.fov,
                              options.verify_resolution)
        stats["time_verify"] = time.perf_counter() - tv
        if not verdict.ok:
            return done(Status.INVALID_MOTION_PLAN, f"the plan failed independent verification: {verdict.message}")
        return done(Status.SUCCESS, verdict.message, q, verdict.visible_fraction)
