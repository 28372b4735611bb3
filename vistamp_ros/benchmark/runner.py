"""Run the benchmark: problem sets, one worker process per (planner, scene), trials.jsonl, reports.

Layout of the output directory::

    problems_<experiment>.json   the pre-generated trials (shared by every planner)
    trials.jsonl                 one JSON object per finished trial (appended as they finish)
    run.json                     configuration, selected trial indices, per-task setup time / crashes, wall time
    machine.json                 CPU, cores, load average at start / end, versions, git commit
    kernels.json                 kernel micro-benchmarks (experiment "kernels")
    summary.md, amortized.png, success_vs_budget.png
    state/<experiment>_<planner>/  roadmaps (and VI-tree) of PRM variants, for --resume
    logs/<experiment>_<planner>.log  the worker's stdout / stderr

Parallelism is across tasks (planners), never across the trials of one task: a PRM variant's trials must run in
order on one roadmap. A worker that dies is reported in run.json / summary.md; its missing trials are not written,
so ``--resume`` retries them.
"""

from __future__ import annotations

import json
import multiprocessing as mp
import os
import queue as queue_mod
import sys
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path

from vistamp_ros.benchmark import machine, report
from vistamp_ros.benchmark.problems import ProblemSet, balanced_indices
from vistamp_ros.benchmark.report import read_records
from vistamp_ros.benchmark.ablations import split_variant
from vistamp_ros.benchmark.worker import Task, run_task


@dataclass
class ExperimentSpec:
    """One experiment: ``kind`` "sim" (Table II generator) or "cell" (Table III generator)."""

    name: str
    kind: str
    robot: str
    scene: str
    planners: list
    trials: int
    time_limit: float
    balanced: bool = False  # equal numbers of trials per group (room), in trial order


@dataclass
class RunConfig:
    out: Path
    experiments: list
    alpha: float = 0.75
    seed: int = 0
    workers: int = 2
    resume: bool = False
    same_starts: bool = False  # every planner gets the same start per trial (default: the paper's protocol)
    kernels: bool = False
    inline: bool = False  # run tasks in this process (debugging); no crash isolation
    structures: Path | None = None  # VI-trees shared across runs (<dir>/<scene>/vi_tree.npz); builds then not timed
    progress: bool = True
    argv: list = field(default_factory=list)


# ----- problems ------------------------------------------------------------------------------------------------
def _generate(spec: ExperimentSpec, seed: int, n: int) -> ProblemSet:
    from vistamp_ros.benchmark.problems import generate_cell_problems, generate_sim_problems
    from vistamp_ros.robot.model import load_robot
    from vistamp_ros.scene.loader import load_scene

    robot, scene = load_robot(spec.robot), load_scene(spec.scene)
    if spec.kind == "cell":
        return generate_cell_problems(robot, scene, n, seed)
    return generate_sim_problems(robot, scene, n, seed)


def select_indices(problems: ProblemSet, spec: ExperimentSpec) -> list[int] | None:
    """The trial indices this spec runs, or None when the set is too small."""
    if not spec.balanced:
        return [t.index for t in problems.trials[: spec.trials]] if len(problems.trials) >= spec.trials else None
    groups = sorted({t.group for t in problems.trials})
    per = -(-spec.trials // max(len(groups), 1))
    idx = balanced_indices(problems, per)
    if len(idx) < per * len(groups):
        return None
    return idx


def prepare_problems(spec: ExperimentSpec, cfg: RunConfig) -> tuple[Path, list[int]]:
    """Load (resume) or generate and save the problem set; return its path and the selected indices."""
    path = cfg.out / f"problems_{spec.name}.json"
    if path.exists() and cfg.resume:
        problems = ProblemSet.load(path)
        if problems.meta.get("seed") != cfg.seed or problems.meta.get("scene") != spec.scene:
            raise SystemExit(f"{path}: made with seed {problems.meta.get('seed')} / scene "
                             f"{problems.meta.get('scene')}, not {cfg.seed} / {spec.scene}")
        idx = select_indices(problems, spec)
        if idx is not None:
            return path, idx
    n = spec.trials
    while True:
        problems = _generate(spec, cfg.seed, n)  # prefix-stable: trial i is the same for any n
        idx = select_indices(problems, spec)
        if idx is not None:
            problems.save(path)
            return path, idx
        n *= 2


# ----- bookkeeping ---------------------------------------------------------------------------------------------
def build_tasks(cfg: RunConfig, prepared: dict, done: set) -> list[Task]:
    tasks = []
    for spec in cfg.experiments:
        path, indices = prepared[spec.name]
        for planner in spec.planners:
            todo = [i for i in indices if (spec.name, planner, i) not in done]
            if todo:
                tag = f"{spec.name}_{planner.replace('@', '_at').replace('/', '_')}"
                tasks.append(Task(spec.name, planner, spec.robot, spec.scene, str(path), todo, spec.time_limit,
                                  cfg.alpha, cfg.seed, state_dir=str(cfg.out / "state" / tag),
                                  same_starts=cfg.same_starts))
    return tasks


def share_structures(tasks: list[Task], cfg: RunConfig, before: bool) -> None:
    """``--structures DIR``: seed each FOV-PRM task's state with a cached VI-tree (before), or store the VI-tree a
    task built (after). The session checks the cache key (scene geometry + options) and rebuilds on a mismatch."""
    if cfg.structures is None:
        return
    import shutil

    for t in tasks:
        if split_variant(t.planner)[0] != "fov_prm" or not t.state_dir:
            continue
        shared, local = Path(cfg.structures) / t.scene / "vi_tree.npz", Path(t.state_dir) / "vi_tree.npz"
        src, dst = (shared, local) if before else (local, shared)
        if src.exists() and not dst.exists():
            dst.parent.mkdir(parents=True, exist_ok=True)
            shutil.copyfile(src, dst)


# ----- execution -----------------------------------------------------------------------------------------------
def _process_main(task: Task, q, log_path: str) -> None:
    """Worker process entry: output to a log file (also C-level), messages to the queue."""
    fd = os.open(log_path, os.O_WRONLY | os.O_CREAT | os.O_APPEND, 0o644)
    os.dup2(fd, 1), os.dup2(fd, 2)
    sys.stdout = os.fdopen(1, "w", buffering=1)
    sys.stderr = os.fdopen(2, "w", buffering=1)
    try:
        run_task(task, lambda kind, payload: q.put((kind, payload)))
    except BaseException as exc:  # noqa: BLE001 - report, then die with an error code
        import traceback

        q.put(("error", {"task": task.key, "error": f"{type(exc).__name__}: {exc}",
                         "traceback": traceback.format_exc()}))
        raise SystemExit(1)


class _Sink:
    """Writes trial records to trials.jsonl, tracks task events, drives the progress bar."""

    def __init__(self, cfg: RunConfig, total: int):
        self.path = cfg.out / "trials.jsonl"
        self.file = self.path.open("a")
        self.tasks: dict[str, dict] = {}
        self.bar = None
        if cfg.progress:
            from tqdm import tqdm

            self.bar = tqdm(total=total, unit="trial", dynamic_ncols=True, file=sys.stderr)

    def __call__(self, kind: str, payload: dict) -> None:
        if kind == "trial":
            self.file.write(json.dumps(payload) + "\n")
            self.file.flush()
            info = self.tasks.setdefault(f"{payload['experiment']}/{payload['planner']}", {})
            info["trials"] = info.get("trials", 0) + 1
            if self.bar is not None:
                self.bar.set_postfix_str(f"{payload['experiment']}/{payload['planner']} #{payload['trial']} "
                                         f"{payload['status']} {payload['planning_time']:.1f}s")
                self.bar.update(1)
        else:
            self.tasks.setdefault(payload["task"], {}).update({kind: payload})

    def close(self) -> None:
        self.file.close()
        if self.bar is not None:
            self.bar.close()


def execute(tasks: list[Task], cfg: RunConfig, sink: _Sink) -> list[dict]:
    """Run the tasks on ``cfg.workers`` processes; returns crash reports."""
    if cfg.inline:
        for t in tasks:
            run_task(t, sink)
        return []
    logs = cfg.out / "logs"
    logs.mkdir(parents=True, exist_ok=True)
    ctx = mp.get_context("spawn")
    q = ctx.Queue()
    pending, running, finished, crashes, dead_polls = list(tasks), {}, set(), [], {}
    try:
        _drive(pending, running, finished, crashes, dead_polls, cfg, sink, logs, ctx, q)
    finally:  # interrupted (Ctrl-C, SIGTERM: see cli.main) or failed: no worker may go on writing state
        for p, _t in running.values():
            if p.is_alive():
                p.terminate()
        for p, _t in running.values():
            p.join(timeout=10)
    return crashes


def _drive(pending, running, finished, crashes, dead_polls, cfg, sink, logs, ctx, q) -> None:
    """Start workers while there are free slots, pass their messages to the sink, reap finished or dead ones."""
    while pending or running:
        while pending and len(running) < max(1, cfg.workers):
            t = pending.pop(0)
            log = logs / f"{Path(t.state_dir).name}.log"
            p = ctx.Process(target=_process_main, args=(t, q, str(log)), name=t.key, daemon=False)
            p.start()
            running[t.key] = (p, t)
        try:
            kind, payload = q.get(timeout=0.5)
            sink(kind, payload)
            if kind in ("done", "error"):
                finished.add(payload["task"])
            continue
        except queue_mod.Empty:
            pass
        for key, (p, t) in list(running.items()):
            if p.exitcode is None:
                continue
            if key in finished and p.exitcode == 0:
                p.join()
                del running[key]
                continue
            dead_polls[key] = dead_polls.get(key, 0) + 1
            if dead_polls[key] >= 3:  # queue drained for a while: the worker died
                done_n = sink.tasks.get(key, {}).get("trials", 0)
                crashes.append({"task": key, "exitcode": p.exitcode, "trials_done": done_n,
                                "trials_planned": len(t.indices),
                                "error": sink.tasks.get(key, {}).get("error", {}).get("error", "")})
                p.join()
                del running[key]


# ----- the whole run -------------------------------------------------------------------------------------------
def run(cfg: RunConfig) -> dict:
    t_start = time.time()
    cfg.out.mkdir(parents=True, exist_ok=True)
    trials_path = cfg.out / "trials.jsonl"
    if trials_path.exists() and not cfg.resume and trials_path.stat().st_size > 0:
        raise SystemExit(f"{trials_path} exists: pass --resume to continue it, or choose another --out")
    state = cfg.out / "state"
    if not cfg.resume and state.is_dir() and any(p.is_file() for p in state.rglob("*")):
        # a fresh run must not start from roadmaps / VI-trees another (e.g. interrupted) run left behind
        raise SystemExit(f"{state} holds saved roadmaps from an earlier run: pass --resume to continue from them, "
                         f"or choose another --out")
    info = machine.machine_info()
    prev = _read_json(cfg.out / "machine.json") if cfg.resume else {}
    (cfg.out / "machine.json").write_text(json.dumps({**prev, "start": info}, indent=1))
    if cfg.kernels and not (cfg.resume and (cfg.out / "kernels.json").exists()):
        from vistamp_ros.benchmark.kernels import run_kernels

        (cfg.out / "kernels.json").write_text(json.dumps(run_kernels(), indent=1))
    prepared = {spec.name: prepare_problems(spec, cfg) for spec in cfg.experiments}
    done = {(r["experiment"], r["planner"], r["trial"]) for r in read_records(trials_path)}
    tasks = build_tasks(cfg, prepared, done)
    sink = _Sink(cfg, sum(len(t.indices) for t in tasks))
    share_structures(tasks, cfg, before=True)
    try:
        crashes = execute(tasks, cfg, sink)
    finally:
        sink.close()
    share_structures(tasks, cfg, before=False)
    prev_run = _read_json(cfg.out / "run.json") if cfg.resume else {}
    run_info = {
        "argv": cfg.argv, "alpha": cfg.alpha, "seed": cfg.seed, "workers": cfg.workers,
        "same_starts": cfg.same_starts,
        "experiments": [{**asdict(s), "problems": str(prepared[s.name][0]), "indices": prepared[s.name][1]}
                        for s in cfg.experiments],
        "tasks": {**prev_run.get("tasks", {}), **sink.tasks},
        "crashes": prev_run.get("crashes", []) + crashes,
        "wall_time": time.time() - t_start, "sessions": prev_run.get("sessions", 0) + 1,
    }
    (cfg.out / "run.json").write_text(json.dumps(run_info, indent=1, default=str))
    m = _read_json(cfg.out / "machine.json")
    m["end"] = machine.machine_info(light=True)
    (cfg.out / "machine.json").write_text(json.dumps(m, indent=1))
    report.write_reports(cfg.out)
    return run_info


def _read_json(path: Path) -> dict:
    try:
        return json.loads(path.read_text())
    except (OSError, json.JSONDecodeError):
        return {}
