"""FOV-RRT-Connect: FOV-RRT's goal step with RRT-Connect's two trees (an extension beyond the paper, opt-in as its
own planner, ``fov_rrt_connect``; ``fov_rrt`` stays the paper's Algorithm 5).

FOV-RRT (Algorithm 5) grows one tree from the start; after each new node c' its oracle ("is close": a clear line of
sight from FK(c') or a glance point) calls VisIK, which returns a state t that sees the target, and the tree tries
the straight edge c' -> t. When that edge collides, t is thrown away. In a narrow place (a container, a room behind
a door) the goals VisIK finds are good but the start tree has to find its own way in to one of them.

Here every such t that is a valid state becomes a root of a *goal tree* (one forest: ``SearchTree`` roots have
parent -1) and the two trees are grown towards each other as in RRT-Connect (Kuffner & LaValle 2000): each
iteration extends one tree towards a random sample and then greedily connects the other tree to the new node;
the trees swap roles every iteration. The goal trees grow out of the narrow place from the goals while the start
tree explores. A path is found when the trees meet (start -> meeting node -> the goal root), or, as in FOV-RRT,
when the edge c' -> t is free. Until the first goal exists only the start tree grows (FOV-RRT's loop). The VI-tree
is not used (as FOV-RRT).

Two further options, both ours:

* ``shell_goals``: goals also come from one bounded attempt of `shell_goals.shell_goal_attempt` (apex positions
  drawn in the target's distance shell, lifted by IK; a mobile robot's bases only where it can drive from the
  start, `base_reach.DrivableBases`) while no goal tree exists and then whenever fewer attempts were made than
  half the goal trees' nodes (OMPL RRTConnect's rule for drawing its next goal: it counts every ``sampleGoal``
  call, failed or not), so goals appear even when no start-tree node has a line of sight (a target in a container
  seen only from above its opening). None: goals from the start tree alone.
* ``stow`` (off by default, measured no better): a mobile robot's trees fold the arm as FOV-PRM's roadmap does (`retract.py`): the start and every goal
  root get their chain to the arm-folded twin (straight or staged; the start also a bounded arm RRT-Connect) as
  tree nodes, and a share of the samples keeps the arm at the stow pose, so base motions through a door are grown
  with the arm folded.
* sampling inside a wound start's joint box (always): see ``_sampler``.
* ``max_extension``: the step of both trees. Measured on the double room (docs/results/fov_rrt_connect): the goal
  trees must creep out of a container, and FOV-RRT's 1.5 makes most of their first steps collide.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from vistamp_ros.planning.algorithms.fov_rrt import FOVRRTOptions, first_glance
from vistamp_ros.planning.algorithms.vis_ik import vis_ik
from vistamp_ros.planning.base_reach import DrivableBases
from vistamp_ros.planning.outcome import SearchOutcome
from vistamp_ros.planning.query import Query
from vistamp_ros.planning.retract import arm_connect, first_free_chain
from vistamp_ros.planning.rrt_loop import SAMPLE_BATCH
from vistamp_ros.planning.shell_goals import ShellGoals, shell_goal_attempt
from vistamp_ros.planning.tree import SearchTree, extend


@dataclass(frozen=True)
class StowFolding:
    sample_share: float = 0.25  # samples with the arm at the stow pose (FOV-PRM's stow slice takes half)
    start_rrt_nodes: int = 300  # the start's arm RRT-Connect to its folded twin when no chain is free (retract.py)


@dataclass(frozen=True)
class FOVRRTConnectOptions:
    # FOV-RRT's oracle, VisIK, glance points, extension length and sampling, unchanged
    fov_rrt: FOVRRTOptions = field(default_factory=FOVRRTOptions)
    max_goal_roots: int = 64  # ours: goal trees kept (later goals are dropped: the forest's nearest scans grow)
    max_nodes: int = 200_000  # both trees together
    shell_goals: ShellGoals | None = field(default_factory=ShellGoals)  # ours (module docstring)
    max_extension: float | None = 0.75  # ours; None would be FOV-RRT's (module docstring)
    # ours: until the first goal root exists, shell attempts per start-tree step (OMPL's RRTConnect grows nothing
    # until its first goal). An attempt and a step cost about the same (~0.3 ms, double room), so 3 gives the
    # attempts ~3/4 of the time; measured 1 / 3 / 9 on 40 door trials of the tuning seed 7373 (docs/results)
    first_goal_attempts: int = 3
    # ours (module docstring), mobile robots only; off: no gain measured (docs/results/ablations: 40 sim trials,
    # 97.5 % with it, 100 % without; door room from random starts 19/20 either way on the tuning seed)
    stow: StowFolding | None = None


def plan_fov_rrt_connect(query: Query, options: FOVRRTConnectOptions = FOVRRTConnectOptions()) -> SearchOutcome:
    o = options.fov_rrt
    step = o.max_extension if options.max_extension is None else options.max_extension
    t0 = time.perf_counter()
    weights = query.robot.joint_weights
    start_tree = SearchTree(query.start, weights)
    folding = options.stow is not None and query.robot.n_base > 0 and query.robot.stow_arm is not None
    if folding and query.node_ok is not None:  # the stow pose must lie in the wound start's joint box
        folding = bool(query.node_ok(query.world.retracted(query.start)[None])[0])
    goal_trees: SearchTree | None = None  # the forest, made with the first goal root
    counts = {"vis_ik_calls": 0, "goal_roots": 0, "shell_attempts": 0, "shell_attempts_first_root": 0}

    def stats() -> dict:
        return {"tree_nodes": start_tree.size, "goal_tree_nodes": 0 if goal_trees is None else goal_trees.size,
                "time_search": time.perf_counter() - t0, **counts}

    def goal_step(i: int) -> bool:
        """FOV-RRT's step at start-tree node i; True when the edge to its VisIK goal closed the path."""
        c = start_tree.node(i)
        eye = first_glance(query, c, o)
        if eye is None:
            return False
        counts["vis_ik_calls"] += 1
        t = vis_ik(query, c, o.vis_ik, eye=eye)
        if t is None:
            return False
        if query.edge_valid(c, t):
            start_tree.add(t, i)
            return True
        if query.valid(t):
            add_goal_root(t)
        return False

    def add_goal_root(t: np.ndarray) -> None:
        nonlocal goal_trees
        if counts["goal_roots"] >= options.max_goal_roots:
            return
        if goal_trees is None:
            goal_trees = SearchTree(t, weights)
            counts["shell_attempts_first_root"] = counts["shell_attempts"]
            root = 0
        else:
            root = goal_trees.add(t, -1)
        counts["goal_roots"] += 1
        if folding:
            _add_chain(goal_trees, root, first_free_chain(query, t))

    def shell_goal_due() -> bool:
        if options.shell_goals is None or counts["goal_roots"] >= options.max_goal_roots:
            return False
        return goal_trees is None or counts["shell_attempts"] < goal_trees.size / 2

    shell = options.shell_goals
    drivable = DrivableBases(query) if shell is not None and shell.drivable_bases and query.robot.n_base else None

    def try_shell_goal() -> int | None:
        """A shell goal as a new goal root; its index, or None."""
        counts["shell_attempts"] += 1
        t = shell_goal_attempt(query, shell, drivable)
        if t is None:
            return None
        add_goal_root(t)
        return goal_trees.size - 1

    def shell_root() -> int | None:
        """One attempt; until the first goal root, up to ``first_goal_attempts`` (counts, not time: same seed, same
        plan)."""
        root, tries = try_shell_goal(), 1
        while root is None and goal_trees is None and tries < options.first_goal_attempts and not query.expired():
            root, tries = try_shell_goal(), tries + 1
        return root

    if query.sees(query.start):
        return SearchOutcome.found(start_tree.path_to(0), **stats())
    if goal_step(0):
        return SearchOutcome.found(start_tree.path_to(start_tree.size - 1), **stats())
    if folding:
        twin = query.world.retracted(query.start)
        chain = first_free_chain(query, query.start)
        if chain is None and query.valid(twin):
            chain = arm_connect(query, query.start, twin, options.stow.start_rrt_nodes)
        _add_chain(start_tree, 0, chain)
    sample = _sampler(query, o.start_arm_share, options.stow if folding else None)
    samples, used = np.zeros((0, len(query.start))), 0
    grow_start = True
    while not query.expired() and start_tree.size + (goal_trees.size if goal_trees else 0) < options.max_nodes:
        if used == len(samples):
            samples, used = sample(SAMPLE_BATCH), 0
        q_rand = samples[used]
        used += 1
        if shell_goal_due():
            root = shell_root()
            if root is not None:  # try to connect the start tree to the new goal at once (RRT-Connect's CONNECT)
                met = extend(query, start_tree, goal_trees.node(root), step, greedy=True, on_new=goal_step)
                if met is True:
                    return SearchOutcome.found(start_tree.path_to(start_tree.size - 1), **stats())
                if met is not None and np.array_equal(start_tree.node(met), goal_trees.node(root)):
                    return SearchOutcome.found(_join(start_tree, met, goal_trees, root), **stats())
        if grow_start or goal_trees is None:
            new = extend(query, start_tree, q_rand, step, o.greedy, on_new=goal_step)
            if new is True:  # the goal step closed the path
                return SearchOutcome.found(start_tree.path_to(start_tree.size - 1), **stats())
            if new is not None and goal_trees is not None:
                met = extend(query, goal_trees, start_tree.node(new), step, greedy=True)
                if met is not None and np.array_equal(goal_trees.node(met), start_tree.node(new)):
                    return SearchOutcome.found(_join(start_tree, new, goal_trees, met), **stats())
        else:
            new = extend(query, goal_trees, q_rand, step, o.greedy)
            if new is not None:
                met = extend(query, start_tree, goal_trees.node(new), step, greedy=True,
                              on_new=goal_step)
                if met is True:
                    return SearchOutcome.found(start_tree.path_to(start_tree.size - 1), **stats())
                if met is not None and np.array_equal(start_tree.node(met), goal_trees.node(new)):
                    return SearchOutcome.found(_join(start_tree, met, goal_trees, new), **stats())
        grow_start = not grow_start
    return SearchOutcome.timed_out(
        f"FOV-RRT-Connect found no path to a state that sees the target in time ({start_tree.size} start-tree "
        f"nodes, {counts['goal_roots']} goal trees with {stats()['goal_tree_nodes']} nodes, "
        f"{counts['vis_ik_calls']} VisIK calls, {counts['shell_attempts']} shell goal attempts)", **stats())


def _add_chain(tree: SearchTree, parent: int, chain) -> None:
    """Append a via-state chain below node ``parent`` (nothing for None)."""
    for v in chain or ():
        parent = tree.add(np.asarray(v, dtype=np.float64), parent)


def _sampler(query: Query, start_arm_share: float, stow: StowFolding | None):
    """FOV-RRT's sampling (a share of a mobile robot's states at the start's arm joints) inside the query's joint
    box (``query.node_ok``: a wound start's search is confined to the winding its path is shifted back from, so a
    tree node outside it would shift out of the joint limits), with (``stow``) a share of the arms at the stow
    pose."""
    world, rng, nb = query.world, query.rng, query.robot.n_base
    start_arm = np.array(query.start[nb:], dtype=np.float64) if nb else None
    stow_arm = None if stow is None else np.asarray(query.robot.stow_arm, dtype=np.float64)

    def sample(n: int) -> np.ndarray:
        q = world.sample(rng, n, start_arm, start_arm_share, within=query.node_ok)
        if stow_arm is not None:
            q[rng.random(n) < stow.sample_share, nb:] = stow_arm
        return q

    return sample


def _join(start_tree: SearchTree, i: int, goal_trees: SearchTree, j: int) -> np.ndarray:
    """start -> start_tree node i (== goal_trees node j) -> j's goal root."""
    return np.concatenate([start_tree.path_to(i), goal_trees.path_to(j)[::-1][1:]])
