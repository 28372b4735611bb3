"""Benchmark problem sets: drawn once from a seed, saved to JSON, shared by every planner (paper Sec. V).

Simulated double room (Table II), ``generate_sim_problems``:

* region: uniform among the scene's target regions (22 in ``double_room``: 12 shelf slabs of the windows room,
  10 container cavities of the door room), *uniform per region* - not proportional to volume - so the shelves
  (12/22 = 55 %) and the containers (45 %) are both well represented, as in the paper's 57 / 43 window / door
  split implied by Table II's rates (57 % window); the region's ``group`` ("window" / "door") is recorded;
* centre uniform in the region box; radius = the centre's exact clearance to the nearest obstacle
  (``clearance.scene_clearance``), capped at ``radius_cap`` (0.15 m). Centres with clearance below
  ``radius_floor`` (0.02 m) are *redrawn* rather than clamped, so the ball never reaches into an obstacle and the
  radius always equals min(clearance, cap);
* RRT variants start from the scene's fixed start (``corridor``); PRM variants get a random start per trial:
  joints uniform in their limits (base x, y in the workspace), base outside ``exclude_xy`` (the door-less windows
  room, x in [0, 2.25], y in [-2.25, 2.25], so that every task is feasible), valid by the ``FastChecker`` *and*
  the ``ExactChecker``.

Physical cell (Table III), ``generate_cell_problems``: a mug (0.08 x 0.08 x 0.10 m) and a pen holder
(0.07 x 0.07 x 0.11 m) standing upright on the same surface (table or one of the three shelf tiers, uniform),
footprints inside the region's xy box, not overlapping each other, clear of the scene's boxes, the pen holder's
centre within ``max_gap`` (0.15 m, horizontal) of the mug's - the paper gives no distribution. The gap bounds the
enclosing ball's radius (about 0.10-0.125 m): a 10 deg beam covers 75 % of a ball of radius r only from about
8 r away, and the fixed arm's apex cannot get much farther than ~1.2 m from targets on the table or the shelves. Target = minimum enclosing sphere of the 16 corners.
The objects are not added to the scene as obstacles. Every planner starts from ``home``.

Randomness: trial i uses generators seeded by ``SeedSequence(seed, spawn_key=(i, k))``, so trial i is the same
whatever ``n`` is (a 20-trial set is a prefix of the 200-trial set).
"""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from vistamp_ros.benchmark.clearance import scene_clearance
from vistamp_ros.geometry.enclosing_sphere import minimum_enclosing_sphere
from vistamp_ros.geometry.primitives import Sphere
from vistamp_ros.planning.registry import is_roadmap_planner

FORMAT_VERSION = 1
# Base positions excluded from PRM starts, per scene: the door-less room (paper: "excluding configurations inside
# door-less room in order to assure task feasibility").
EXCLUDED_START_XY = {"double_room": ((0.0, -2.25), (2.25, 2.25))}
MUG = ("mug", (0.08, 0.08, 0.10))
PEN_HOLDER = ("pen_holder", (0.07, 0.07, 0.11))


@dataclass
class Trial:
    """One pre-generated task. ``objects`` (cell only): [{"name", "lo", "hi"}] boxes the target encloses."""

    index: int
    region: str
    group: str
    center: list
    radius: float
    start_rrt: list
    start_prm: list
    clearance: float | None = None
    objects: list = field(default_factory=list)

    @property
    def target(self) -> Sphere:
        return Sphere(np.asarray(self.center), self.radius)

    def start_for(self, planner: str, same: bool = False) -> np.ndarray:
        """The start this planner family gets: PRM variants (roadmap planners) the random one, others the fixed
        (the paper's protocol); ``same``: every planner the random one (paired comparisons)."""
        random_start = same or is_roadmap_planner(planner)
        return np.asarray(self.start_prm if random_start else self.start_rrt, dtype=np.float64)


@dataclass
class ProblemSet:
    meta: dict
    trials: list

    def __post_init__(self) -> None:
        self.meta = json.loads(json.dumps(self.meta))  # JSON-normal (tuples -> lists) so save/load is identity

    def save(self, path: str | Path) -> Path:
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_suffix(path.suffix + ".tmp")
        tmp.write_text(json.dumps({"meta": self.meta, "trials": [asdict(t) for t in self.trials]}, indent=1))
        tmp.replace(path)
        return path

    @staticmethod
    def load(path: str | Path) -> "ProblemSet":
        data = json.loads(Path(path).read_text())
        if data.get("meta", {}).get("format") != FORMAT_VERSION:
            raise ValueError(f"{path}: unsupported problem-set format {data.get('meta', {}).get('format')}")
        return ProblemSet(data["meta"], [Trial(**t) for t in data["trials"]])

    def subset(self, indices) -> "ProblemSet":
        keep = set(int(i) for i in indices)
        return ProblemSet(dict(self.meta), [t for t in self.trials if t.index in keep])


def trial_rng(seed: int, index: int, stream: int) -> np.random.Generator:
    return np.random.default_rng(np.random.SeedSequence(int(seed), spawn_key=(int(index), int(stream))))


def balanced_indices(problems: ProblemSet, per_group: int) -> list[int]:
    """The first ``per_group`` trials of each group, in trial order (``--quick``: 10 per room)."""
    counts: dict[str, int] = {}
    out = []
    for t in problems.trials:
        if counts.get(t.group, 0) < per_group:
            counts[t.group] = counts.get(t.group, 0) + 1
            out.append(t.index)
    return out


def _default_start(scene, robot, name: str | None) -> np.ndarray:
    states = [s for s in scene.start_states.values() if s.robot == robot.name] or list(scene.start_states.values())
    if name is not None:
        states = [scene.start_states[name]]
    if not states:
        raise ValueError(f"scene {scene.name} has no start state for {robot.name}")
    return np.asarray(states[0].q, dtype=np.float64)


def _draw_target(scene, regions, rng, radius_cap: float, radius_floor: float, solid) -> tuple:
    for _ in range(10_000):
        reg = regions[rng.integers(len(regions))]
        c = rng.uniform(reg.lo, reg.hi)
        clr = float(scene_clearance(scene, c[None])[0])
        if clr >= radius_floor and not bool(solid.contains(c[None])[0]):
            return reg, c, clr, min(clr, radius_cap)
    raise RuntimeError(f"no target centre with clearance >= {radius_floor} m found in {scene.name}")


def sample_prm_start(robot, scene, fast, exact, rng, exclude_xy=None, batch: int = 64,
                     max_batches: int = 2000) -> np.ndarray:
    """A random state valid by both checkers whose base (x, y) lies outside the ``exclude_xy`` = (lo, hi) box."""
    lo, hi = np.array(robot.lower, dtype=float), np.array(robot.upper, dtype=float)
    if robot.n_base:
        lo[:2] = np.maximum(lo[:2], scene.workspace_lo[:2])
        hi[:2] = np.minimum(hi[:2], scene.workspace_hi[:2])
    for _ in range(max_batches):
        Q = rng.uniform(lo, hi, size=(batch, robot.dof))
        if robot.n_base and exclude_xy is not None:
            ex_lo, ex_hi = np.asarray(exclude_xy[0]), np.asarray(exclude_xy[1])
            Q = Q[~np.all((Q[:, :2] >= ex_lo) & (Q[:, :2] <= ex_hi), axis=1)]
        for q in Q[fast.states_valid(Q)] if len(Q) else []:
            if exact.state_valid(q):
                return q
    raise RuntimeError(f"no valid PRM start found in {scene.name}")


def shoulder_wound_start(robot, base_state: np.ndarray, exact, rng, lift_range=(-2 * np.pi, -5.6)) -> np.ndarray:
    """A start with the arm uniform in its limits but the shoulder lift in ``lift_range`` (near -2 pi: inside the
    limits, wound where the upper arm cannot swing through the base to the stow pose's winding), the base of
    ``base_state``, collision-free by ``exact`` (issue 21's "stuck-shoulder" starts)."""
    lift = robot.joint_names.index("shoulder_lift_joint")
    while True:
        q = np.array(base_state, dtype=np.float64)
        q[robot.n_base:] = rng.uniform(robot.lower[robot.n_base:], robot.upper[robot.n_base:])
        q[lift] = rng.uniform(*lift_range)
        if exact.state_valid(q):
            return q


def generate_sim_problems(robot, scene, n: int, seed: int, radius_cap: float = 0.15, radius_floor: float = 0.02,
                          exclude_xy="auto", rrt_start: str | None = None, fast=None, exact=None) -> ProblemSet:
    """``n`` simulated-room trials (see the module docstring); checkers are built when not given."""
    from vistamp_ros.collision.exact import ExactChecker
    from vistamp_ros.collision.fast import FastChecker
    from vistamp_ros.scene.solids import SolidTester

    fast = fast or FastChecker(robot, scene)
    exact = exact or ExactChecker(robot, scene)
    solid = SolidTester(scene)
    if exclude_xy == "auto":
        exclude_xy = EXCLUDED_START_XY.get(scene.name)
    regions = list(scene.target_regions.values())
    start = _default_start(scene, robot, rrt_start)
    trials = []
    for i in range(n):
        reg, c, clr, r = _draw_target(scene, regions, trial_rng(seed, i, 0), radius_cap, radius_floor, solid)
        q = sample_prm_start(robot, scene, fast, exact, trial_rng(seed, i, 1), exclude_xy)
        trials.append(Trial(i, reg.name, reg.group, c.tolist(), float(r), start.tolist(), q.tolist(), clr))
    meta = {"format": FORMAT_VERSION, "kind": "sim", "scene": scene.name, "scene_hash": scene.content_hash(),
            "robot": robot.name, "seed": int(seed), "n": int(n), "radius_cap": radius_cap,
            "radius_floor": radius_floor, "exclude_xy": exclude_xy, "region_choice": "uniform per region"}
    return ProblemSet(meta, trials)


def _box_at(center_xy, z0: float, size) -> np.ndarray:
    half = 0.5 * np.asarray(size[:2])
    return np.array([[center_xy[0] - half[0], center_xy[1] - half[1], z0],
                     [center_xy[0] + half[0], center_xy[1] + half[1], z0 + size[2]]])


def _overlaps(a: np.ndarray, boxes: np.ndarray, tol: float = 1e-6) -> bool:
    """Interior overlap of box ``a`` (2,3) with any of ``boxes`` (B,2,3) (touching faces do not count)."""
    if len(boxes) == 0:
        return False
    return bool(np.any(np.all((a[0] + tol < boxes[:, 1]) & (boxes[:, 0] < a[1] - tol), axis=1)))


def _corners(box: np.ndarray) -> np.ndarray:
    return np.array([[box[i][0], box[j][1], box[k][2]] for i in (0, 1) for j in (0, 1) for k in (0, 1)])


def _draw_pair(scene, regions, rng, max_gap: float, solid):
    for _ in range(10_000):
        reg = regions[rng.integers(len(regions))]
        boxes = []
        for _name, size in (MUG, PEN_HOLDER):
            half = 0.5 * np.asarray(size[:2])
            lo_xy, hi_xy = reg.lo[:2] + half, reg.hi[:2] - half
            if np.any(lo_xy > hi_xy):
                break
            xy = rng.uniform(lo_xy, hi_xy)
            if boxes and np.linalg.norm(xy - boxes[0].mean(axis=0)[:2]) > max_gap:
                break
            box = _box_at(xy, float(reg.lo[2]), size)
            if _overlaps(box, scene.boxes) or (boxes and _overlaps(box, np.array(boxes))):
                break
            boxes.append(box)
        if len(boxes) == 2:
            ball = minimum_enclosing_sphere(np.concatenate([_corners(b) for b in boxes]))
            if not bool(solid.contains(ball.center[None])[0]):
                return reg, boxes, ball
    raise RuntimeError(f"no object pair placement found in {scene.name}")


def generate_cell_problems(robot, scene, n: int, seed: int, start: str | None = "home",
                           max_gap: float = 0.15) -> ProblemSet:
    """``n`` cell trials: mug + pen holder on one surface, target = their minimum enclosing sphere."""
    from vistamp_ros.scene.solids import SolidTester

    solid = SolidTester(scene)
    regions = list(scene.target_regions.values())
    q0 = _default_start(scene, robot, start).tolist()
    trials = []
    for i in range(n):
        reg, boxes, ball = _draw_pair(scene, regions, trial_rng(seed, i, 0), max_gap, solid)
        objects = [{"name": name, "lo": b[0].tolist(), "hi": b[1].tolist()}
                   for (name, _size), b in zip((MUG, PEN_HOLDER), boxes)]
        trials.append(Trial(i, reg.name, reg.group, ball.center.tolist(), float(ball.radius), q0, q0,
                            objects=objects))
    meta = {"format": FORMAT_VERSION, "kind": "cell", "scene": scene.name, "scene_hash": scene.content_hash(),
            "robot": robot.name, "seed": int(seed), "n": int(n), "max_gap": max_gap,
            "objects": {MUG[0]: MUG[1], PEN_HOLDER[0]: PEN_HOLDER[1]}, "start": start}
    return ProblemSet(meta, trials)
