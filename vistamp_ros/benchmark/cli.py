"""``vistamp-bench``: the paper's experiments (Table II, Table III, Fig. 6) plus kernel micro-benchmarks.

Examples::

    vistamp-bench --quick                      # ~10-20 min here: 20 sim trials (10 per room), 6 cell trials
    vistamp-bench --paper --out out/bench/paper
    vistamp-bench --paper --out out/bench/paper --resume
    vistamp-bench --experiment sim --planners fov_rrt,ompl_rrtconnect --trials 10 --time-limit 5
    vistamp-bench --report --out out/bench/<dir>  # rebuild summary.md and the plots from trials.jsonl
    vistamp-bench --experiment dynamic --trials 30 --out docs/results/dynamic   # scene changes between queries
    vistamp-bench --experiment trajectory --trials 20 --out docs/results/trajectory  # executed motion duration

Defaults: 200 sim trials at 12 s, 20 cell trials at 60 s. ``--paper``: 200 sim trials at the paper's 120 s, 20
cell trials at 60 s, FOV-PRM with the paper's VI-tree (``fov_prm/min_side_0.1``). ``--quick``: 20 sim trials (10 per room, the first of each room in the 200-trial set) at
12 s and 6 cell trials at 20 s (the paper's 60 s would not fit). ``--time-limit`` / ``--trials`` override
both experiments, ``--cell-time-limit`` / ``--cell-trials`` the cell only. The cell runs the ``--planners`` plus
``prm@30`` (PRM with a 30 deg beam, Table III) unless ``--cell-planners`` is given.
"""

from __future__ import annotations

import argparse
import json
import signal
import sys
import time
from pathlib import Path

from vistamp_ros.planning.registry import planner_names

PLANNERS = ",".join(planner_names())  # every registered planner (the OMPL peers included)


def parse_args(argv: list[str]) -> argparse.Namespace:
    p = argparse.ArgumentParser(prog="vistamp-bench", description=__doc__.split("\n\n")[0],
                                formatter_class=argparse.RawDescriptionHelpFormatter, epilog=__doc__)
    p.add_argument("--experiment", default="all", choices=["sim", "cell", "kernels", "all", "dynamic", "trajectory"],
                   help="dynamic: obstacles added/moved/removed between FOV-PRM queries, repaired vs rebuilt "
                        "roadmap (vistamp_ros/benchmark/dynamic.py; --trials default 30, --time-limit default 10); "
                        "trajectory: blended vs stop-at-waypoint durations (benchmark/trajectory_timing.py; --trials "
                        "default 20, --time-limit default 10)")
    p.add_argument("--planners", default=PLANNERS, help="comma list; name@deg overrides the beam aperture; "
                   "ompl_rrtconnect~R, ompl_ours~R, ompl_shell~R set that OMPL peer's RRTConnect range "
                   "(weighted joint units; default: SessionOptions')")
    p.add_argument("--cell-planners", default=None, help="default: --planners plus prm@30 when prm is listed")
    p.add_argument("--trials", type=int, default=None)
    p.add_argument("--cell-trials", type=int, default=None)
    p.add_argument("--time-limit", type=float, default=None, help="s per trial (default 12 sim, 60 cell)")
    p.add_argument("--cell-time-limit", type=float, default=None)
    p.add_argument("--alpha", type=float, default=0.75)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--workers", type=int, default=2, help="processes, one per (planner, scene) task at a time")
    p.add_argument("--out", type=Path, default=None, help="default out/bench/<timestamp>")
    p.add_argument("--resume", action="store_true", help="skip trials already in trials.jsonl")
    p.add_argument("--report", action="store_true", help="only rebuild the reports of --out")
    p.add_argument("--paper", action="store_true")
    p.add_argument("--quick", action="store_true")
    p.add_argument("--balanced", action="store_true", help="sim: equal trials per room (implied by --quick)")
    p.add_argument("--sim-scene", default="double_room")
    p.add_argument("--sim-robot", default="ur5_mobile")
    p.add_argument("--cell-scene", default="ur5_cell")
    p.add_argument("--cell-robot", default="ur5_fixed")
    p.add_argument("--structures", type=Path, default=None,
                   help="share VI-trees across runs in this dir (their build is then not in trial 0's time)")
    p.add_argument("--same-starts", action="store_true",
                   help="every planner starts each trial from the same state (the random valid start the protocol "
                        "gives the roadmap planners); default: the paper's protocol, the RRTs from the fixed start")
    p.add_argument("--inline", action="store_true", help="run tasks in this process (debugging)")
    p.add_argument("--no-progress", action="store_true")
    p.add_argument("--allow-dirty", action="store_true",
                   help="write into docs/results from a tree with modified or untracked files (refused otherwise)")
    args = p.parse_args(argv)
    if args.paper and args.quick:
        p.error("--paper and --quick are exclusive")
    return args


def _check_planner_name(name: str) -> None:
    """An unknown planner or variant ends the run before anything is generated, with the known names."""
    from vistamp_ros.benchmark.ablations import session_options, split_variant
    from vistamp_ros.benchmark.worker import ompl_peer

    base = ompl_peer(name.split("@")[0])[0]
    if split_variant(base)[0] not in planner_names():
        raise SystemExit(f"unknown planner '{name}' (known: {PLANNERS}, and planner/variant ablations)")
    try:
        session_options(base)
    except ValueError as exc:
        raise SystemExit(str(exc)) from None


def _paper_name(name: str) -> str:
    """``fov_prm`` (and ``fov_prm@deg``) -> ``fov_prm/min_side_0.1``: ``--paper``'s VI-tree; others unchanged."""
    base, at, deg = name.partition("@")
    return f"fov_prm/min_side_0.1{at}{deg}" if base == "fov_prm" else name


def build_config(args: argparse.Namespace, argv: list[str]):
    from vistamp_ros.benchmark.runner import ExperimentSpec, RunConfig

    sim_n, sim_t, cell_n, cell_t, balanced = 200, 12.0, 20, 60.0, args.balanced
    if args.paper:
        sim_t = 120.0
    if args.quick:
        sim_n, cell_n, cell_t, balanced = 20, 6, 20.0, True
    if args.trials is not None:
        sim_n = cell_n = args.trials
    if args.time_limit is not None:
        sim_t = cell_t = args.time_limit
    cell_n = args.cell_trials if args.cell_trials is not None else cell_n
    cell_t = args.cell_time_limit if args.cell_time_limit is not None else cell_t
    planners = [x.strip() for x in args.planners.split(",") if x.strip()]
    if args.cell_planners is not None:
        cell_planners = [x.strip() for x in args.cell_planners.split(",") if x.strip()]
    else:
        cell_planners = planners + (["prm@30"] if "prm" in planners and "prm@30" not in planners else [])
    if args.paper:  # the paper's VI-tree resolution (min_side 0.1 m) for FOV-PRM
        planners, cell_planners = ([_paper_name(n) for n in names] for names in (planners, cell_planners))
    for name in {*planners, *cell_planners}:
        _check_planner_name(name)
    exps = []
    if args.experiment in ("sim", "all"):
        exps.append(ExperimentSpec("sim", "sim", args.sim_robot, args.sim_scene, planners, sim_n, sim_t, balanced))
    if args.experiment in ("cell", "all"):
        exps.append(ExperimentSpec("cell", "cell", args.cell_robot, args.cell_scene, cell_planners, cell_n, cell_t))
    out = args.out or Path("out/bench") / time.strftime("%Y%m%d-%H%M%S")
    return RunConfig(out=out, experiments=exps, alpha=args.alpha, seed=args.seed, workers=args.workers,
                     resume=args.resume, same_starts=args.same_starts,
                     kernels=args.experiment in ("kernels", "all"), inline=args.inline,
                     structures=args.structures,
                     progress=not args.no_progress, argv=["vistamp-bench", *argv])


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    args = parse_args(argv)
    if args.report:
        if args.out is None:
            print("--report needs --out DIR", file=sys.stderr)
            return 2
        from vistamp_ros.benchmark.report import write_reports

        for path in write_reports(args.out):
            print(path)
        return 0
    from vistamp_ros.benchmark.machine import headline_problem

    problem = None if args.allow_dirty or args.out is None else headline_problem(args.out)
    if problem:
        print(f"vistamp-bench: {problem}", file=sys.stderr)
        return 2
    if args.experiment in ("dynamic", "trajectory"):
        from vistamp_ros.benchmark import dynamic, trajectory_timing

        module, trials = {"dynamic": (dynamic, 30), "trajectory": (trajectory_timing, 20)}[args.experiment]
        out = args.out or Path("out/bench") / time.strftime(f"{args.experiment}-%Y%m%d-%H%M%S")
        t0 = time.time()
        module.run(out, args.trials or trials, args.time_limit or 10.0, args.seed, " ".join(["vistamp-bench", *argv]))
        print((out / "summary.md").read_text())
        print(f"wrote {out} in {time.time() - t0:.0f} s")
        return 0
    from vistamp_ros.benchmark.runner import run

    # SIGTERM (e.g. pkill) unwinds like Ctrl-C, so the runner stops its worker processes instead of orphaning them
    previous = signal.signal(signal.SIGTERM, lambda signum, frame: sys.exit(128 + signum))
    try:
        cfg = build_config(args, argv)
        t0 = time.time()
        info = run(cfg)
    finally:
        signal.signal(signal.SIGTERM, previous)
    print((cfg.out / "summary.md").read_text())
    print(f"wrote {cfg.out} in {time.time() - t0:.0f} s; crashes: {json.dumps(info['crashes'])}")
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
