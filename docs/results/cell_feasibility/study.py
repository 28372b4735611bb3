"""Feasibility study of the ur5_cell benchmark trials (10 deg beam, alpha 0.75) for several arm mounts.

Run from /work/main:  .venv/bin/python /tmp/cellstudy/study.py  -> /tmp/cellstudy/results.json
The results beside it came from this script's version in git history before the World/Query split; it was ported
to that API afterwards (same computation).
"""
import json, sys, time
import numpy as np

T0 = time.time(); C0 = time.process_time()
from vistamp_ros.robot.model import load_robot
from vistamp_ros.scene.loader import load_scene
from vistamp_ros.benchmark.problems import generate_cell_problems
from vistamp_ros.planning.query import Query
from vistamp_ros.planning.world import World
from vistamp_ros.planning.lift import lift_positions
from vistamp_ros.robot.ik import ik_flashlight
from vistamp_ros.geometry.primitives import Cone
from vistamp_ros.visibility.fov import visible_fraction_exact
from vistamp_ros.collision.exact import ExactChecker

ALPHA = 0.75
N_POS = int(sys.argv[1]) if len(sys.argv) > 1 else 2000
SEED = 0  # cli.py default --seed
MOUNTS = [("z=0.00 (current)", "ur5_fixed"), ("z=0.40", "/tmp/cellstudy/ur5_z0.4.yaml"),
          ("z=0.75", "/tmp/cellstudy/ur5_z0.75.yaml"), ("x=-0.30,z=0.75", "/tmp/cellstudy/ur5_xm0.3_z0.75.yaml")]

if len(sys.argv) > 2:
    MOUNTS = [m for m in MOUNTS if m[0].startswith(sys.argv[2])]
OUT = sys.argv[3] if len(sys.argv) > 3 else "/tmp/cellstudy/results.json"
scene = load_scene("ur5_cell")
problems = generate_cell_problems(load_robot("ur5_fixed"), scene, 20, SEED)
print(f"setup {time.time()-T0:.1f}s; threshold {min(1.0, ALPHA + 0.02)}", flush=True)

def positions_for(target, reach, rng):
    d = rng.normal(size=(N_POS, 3)); d /= np.linalg.norm(d, axis=1, keepdims=True)
    dist = rng.uniform(6 * target.radius, 2.0, size=N_POS)
    P = target.center + d * dist[:, None]
    return P[reach.contains(P)]

results = {}
for label, rpath in MOUNTS:
    tm = time.time(); cm = time.process_time()
    robot = load_robot(rpath)
    world = World(robot, scene)
    exact = ExactChecker(robot, scene)
    reach = world.reach
    print(f"\n== mount {label}: mount xyz {robot.mount[:3,3]}, apex reach z [{reach.z_min:.2f},{reach.z_max:.2f}] "
          f"radial {reach.radial_max:.2f}", flush=True)
    rows = []
    for t in problems.trials:
        tg = t.target
        rng = np.random.default_rng(np.random.SeedSequence(1234, spawn_key=(t.index,)))
        P = positions_for(tg, reach, rng)
        # 1) goals, exactly as the planners get them
        query = Query.make(world, np.zeros(robot.dof), tg, ALPHA, np.random.default_rng(t.index + 99), np.inf)
        goals = lift_positions(query, P)
        n_goals_exact_ok = sum(bool(exact.state_valid(q)) for q in goals[:10])
        # 2) diagnostics: best exact fraction of (a) ideal beam at the apex (arm ignored), (b) any IK solution,
        #    (c) any collision-free (fast checker) IK solution
        best_geo = best_ik = best_free = 0.0
        n_ik = n_free = 0; best_free_q = None
        for p in P:
            d = tg.center - p; d /= np.linalg.norm(d)
            best_geo = max(best_geo, visible_fraction_exact(Cone(p, d, world.fov), tg, world.occluder))
            sols = ik_flashlight(robot, p, d, rng, n_base_samples=12, n_roll=4, variants="one")
            if len(sols) == 0:
                continue
            n_ik += 1
            ok = world.fast.states_valid(sols)
            # one ik solution's fraction is representative of the beam (same apex and axis; roll only)
            f_any = query.goal.exact_fraction(world.beam(sols[0]))
            best_ik = max(best_ik, f_any)
            if np.any(ok):
                n_free += 1
                for q in sols[ok][:2]:
                    f = query.goal.exact_fraction(world.beam(q))
                    if f > best_free:
                        best_free, best_free_q = f, q
        row = dict(index=t.index, region=t.region, radius=round(t.radius, 4), center=[round(c, 3) for c in t.center],
                   n_pos=int(len(P)), n_ik=n_ik, n_free=n_free, goals=int(len(goals)),
                   goals_exact_ok=f"{n_goals_exact_ok}/{min(10, len(goals))}",
                   best_geo=round(best_geo, 3), best_ik=round(best_ik, 3), best_free=round(best_free, 3))
        rows.append(row)
        print(row, flush=True)
    g = np.array([r["goals"] for r in rows]); bf = np.array([r["best_free"] for r in rows])
    summ = dict(trials_with_goal=int(np.sum(g > 0)), median_goals=float(np.median(g)),
                median_best_free=float(np.median(bf)), median_best_ik=float(np.median([r["best_ik"] for r in rows])),
                median_best_geo=float(np.median([r["best_geo"] for r in rows])),
                wall_s=round(time.time() - tm, 1), cpu_s=round(time.process_time() - cm, 1))
    by_region = {}
    for r in rows:
        by_region.setdefault(r["region"], []).append(r["goals"] > 0)
    summ["feasible_by_region"] = {k: f"{sum(v)}/{len(v)}" for k, v in by_region.items()}
    print("SUMMARY", label, summ, flush=True)
    results[label] = dict(summary=summ, trials=rows)
    json.dump(dict(n_pos=N_POS, seed=SEED, results=results), open(OUT, "w"), indent=1)

print(f"\ntotal wall {time.time()-T0:.1f}s cpu {time.process_time()-C0:.1f}s")
print(f"{'mount':22s} {'feasible':>9s} {'med goals':>9s} {'med best_free':>13s} {'med best_ik':>11s} {'med geo':>8s}")
for k, v in results.items():
    s = v["summary"]
    print(f"{k:22s} {s['trials_with_goal']:>6d}/20 {s['median_goals']:9.1f} {s['median_best_free']:13.3f} "
          f"{s['median_best_ik']:11.3f} {s['median_best_geo']:8.3f}  {s['feasible_by_region']}")
