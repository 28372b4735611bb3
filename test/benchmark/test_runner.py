"""The harness end to end on the tiny scene: well-formed trials.jsonl / summary.md / PNGs / machine.json, resume
skips finished trials and keeps a PRM roadmap, summary numbers equal a direct computation, crashes are reported."""

from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from vistamp_ros.benchmark.cli import main
from vistamp_ros.benchmark.report import write_reports

TINY = ["--experiment", "sim", "--sim-scene", "tiny", "--time-limit", "3", "--no-progress"]
KEYS = {"experiment", "planner", "scene", "trial", "region", "group", "target", "status", "success", "planning_time",
        "phase_times", "build_times", "path_length", "visible_fraction", "verified", "roadmap", "within_cap", "seed"}


def _records(out):
    return [json.loads(line) for line in (out / "trials.jsonl").read_text().splitlines()]


@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("bench") / "run"
    assert main(TINY + ["--planners", "fov_rrt,ompl_rrtconnect", "--trials", "2", "--workers", "1",
                        "--out", str(out)]) == 0
    return out


def test_outputs_well_formed(tiny_run):
    recs = _records(tiny_run)
    assert sorted((r["planner"], r["trial"]) for r in recs) == [
        ("fov_rrt", 0), ("fov_rrt", 1), ("ompl_rrtconnect", 0), ("ompl_rrtconnect", 1)]
    problems = json.loads((tiny_run / "problems_sim.json").read_text())["trials"]
    for r in recs:
        assert KEYS <= set(r)
        assert r["scene"] == "tiny" and r["seed"] == r["trial"]
        assert r["target"]["radius"] == problems[r["trial"]]["radius"]
        assert r["success"] == (r["status"] == "SUCCESS" and r["verified"] and r["planning_time"] <= 3.0)
        assert all(isinstance(v, float) and v >= 0 for v in r["phase_times"].values())
        if r["success"]:
            assert r["path_length"] > 0 and r["visible_fraction"] >= 0.75 and r["n_waypoints"] >= 2
    summary = (tiny_run / "summary.md").read_text()
    assert "| Algorithm | n | All % |" in summary and "| fov_rrt | 2 |" in summary
    assert "| ompl_rrtconnect | 2 |" in summary and "Where the time goes" in summary
    for name in ("amortized.png", "success_vs_budget.png"):
        data = (tiny_run / name).read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 2000
    m = json.loads((tiny_run / "machine.json").read_text())
    assert {"cpu_model", "cores", "loadavg", "python", "numpy", "git_commit"} <= set(m["start"])
    assert "loadavg" in m["end"]


def _row(summary: str, planner: str) -> list[str]:
    line = next(ln for ln in summary.splitlines() if ln.startswith(f"| {planner} | ") and "±" in ln + "–")
    return [c.strip() for c in line.strip("|").split("|")]


def test_summary_equals_direct_computation(tiny_run):
    recs = _records(tiny_run)
    summary = (tiny_run / "summary.md").read_text()
    header = next(ln for ln in summary.splitlines() if ln.startswith("| Algorithm"))
    cols = [c.strip() for c in header.strip("|").split("|")]
    for planner in ("fov_rrt", "ompl_rrtconnect"):
        mine = [r for r in recs if r["planner"] == planner]
        row = dict(zip(cols, _row(summary, planner)))
        assert float(row["All %"]) == pytest.approx(100 * np.mean([r["success"] for r in mine]), abs=0.05)
        for g in {r["group"] for r in mine}:
            sub = [r for r in mine if r["group"] == g]
            rate, n = re.match(r"([\d.]+) \((\d+)\)", row[f"{g.capitalize()} %"]).groups()
            assert int(n) == len(sub) and float(rate) == pytest.approx(100 * np.mean([r["success"] for r in sub]),
                                                                      abs=0.05)
        t = np.array([r["planning_time"] for r in mine if r["success"]])
        if len(t) == 0:
            assert row["Med. (s)"] == "–" and row["Cost / success (s)"] == "–"
            continue
        paid = sum(r["planning_time"] if r["success"] else max(r["planning_time"], r["time_limit"]) for r in mine)
        assert float(row["Cost / success (s)"]) == pytest.approx(paid / len(t), abs=0.006)
        mean, std = (float(x) for x in row["Mean ± std (s)"].split("±"))
        assert mean == pytest.approx(t.mean(), abs=0.006)
        assert std == pytest.approx(t.std(ddof=1) if len(t) > 1 else 0.0, abs=0.006)
        assert float(row["Med. (s)"]) == pytest.approx(np.median(t), abs=0.006)
        assert float(row["Min. (s)"]) == pytest.approx(t.min(), abs=0.006)
        assert float(row["Max. (s)"]) == pytest.approx(t.max(), abs=0.006)


def test_speedup_table_equals_direct_computation(tiny_run):
    """The speed-up over OMPL: medians over the trials both planners solved, and their ratio."""
    recs = _records(tiny_run)
    summary = (tiny_run / "summary.md").read_text().splitlines()
    start = next(i for i, ln in enumerate(summary) if ln.startswith("Speed-up over ompl_rrtconnect"))
    row = next(ln for ln in summary[start:] if ln.startswith("| fov_rrt | "))
    n, med, ref_med, ratio, cost, ref_cost, cost_ratio = [c.strip() for c in row.strip("|").split("|")][1:]
    by = {p: [r for r in recs if r["planner"] == p] for p in ("fov_rrt", "ompl_rrtconnect")}
    paid = {p: sum(r["planning_time"] if r["success"] else max(r["planning_time"], r["time_limit"]) for r in rs)
            / max(1, sum(r["success"] for r in rs)) for p, rs in by.items()}
    if any(r["success"] for r in by["fov_rrt"]) and any(r["success"] for r in by["ompl_rrtconnect"]):
        assert float(cost) == pytest.approx(paid["fov_rrt"], abs=6e-4)
        assert float(ref_cost) == pytest.approx(paid["ompl_rrtconnect"], abs=6e-4)
        assert float(cost_ratio.rstrip("×")) == pytest.approx(paid["ompl_rrtconnect"] / paid["fov_rrt"], abs=0.051)
    solved = {p: {r["trial"]: r["planning_time"] for r in recs if r["planner"] == p and r["success"]}
              for p in ("fov_rrt", "ompl_rrtconnect")}
    both = sorted(set(solved["fov_rrt"]) & set(solved["ompl_rrtconnect"]))
    assert int(n) == len(both)
    if not both:
        assert ratio == "–"
        return
    mine = np.median([solved["fov_rrt"][i] for i in both])
    ref = np.median([solved["ompl_rrtconnect"][i] for i in both])
    assert float(med) == pytest.approx(mine, abs=6e-4) and float(ref_med) == pytest.approx(ref, abs=6e-4)
    assert float(ratio.rstrip("×")) == pytest.approx(ref / mine, abs=0.051)


def test_refuses_to_overwrite_without_resume(tiny_run):
    with pytest.raises(SystemExit):
        main(TINY + ["--planners", "fov_rrt", "--trials", "2", "--out", str(tiny_run)])


def test_resume_skips_finished_trials_and_keeps_the_roadmap(tmp_path):
    out = tmp_path / "r"
    args = TINY + ["--planners", "prm", "--workers", "1", "--out", str(out)]
    assert main(args + ["--trials", "2"]) == 0
    first = _records(out)
    assert main(args + ["--trials", "3", "--resume"]) == 0
    recs = _records(out)
    assert recs[:2] == first  # untouched
    assert [(r["planner"], r["trial"]) for r in recs] == [("prm", 0), ("prm", 1), ("prm", 2)]
    # the resumed worker loaded the saved roadmap: it starts from at least the size the first session left
    assert recs[2]["roadmap"]["nodes"] >= first[1]["roadmap"]["nodes"] > 0
    assert json.loads((out / "run.json").read_text())["sessions"] == 2
    write_reports(out)  # regenerating from the files works too
    assert "| prm | 3 |" in (out / "summary.md").read_text()


def test_worker_crash_is_reported_and_other_tasks_finish(tmp_path):
    out = tmp_path / "c"
    # a 200 deg beam is rejected by FieldOfView when the worker builds its session: that worker dies
    assert main(TINY + ["--planners", "rrt@200,fov_rrt", "--trials", "1", "--workers", "2", "--out", str(out)]) == 0
    run = json.loads((out / "run.json").read_text())
    assert [c["task"] for c in run["crashes"]] == ["sim/rrt@200"]
    assert "ValueError" in run["crashes"][0]["error"]
    assert [r["planner"] for r in _records(out)] == ["fov_rrt"]
    assert "Worker crash" in (out / "summary.md").read_text()


def test_kernel_table_in_summary(tmp_path):
    from vistamp_ros.benchmark.kernels import run_kernels

    k = run_kernels(quick=True)
    assert k["headline"]["fast tier misses (must be 0)"] == 0
    assert all(v > 0 for key, v in k["headline"].items() if key.endswith("/s") or "/s (" in key)
    (tmp_path / "kernels.json").write_text(json.dumps(k))
    write_reports(tmp_path)
    text = (tmp_path / "summary.md").read_text()
    assert "## kernels: ur5_mobile / double_room" in text and "occlusion segments/s (serial)" in text


def test_refuses_to_start_over_saved_state(tmp_path):
    """A fresh run into a directory holding another run's roadmaps would inherit them: it must refuse."""
    out = tmp_path / "s"
    (out / "state" / "sim_prm").mkdir(parents=True)
    (out / "state" / "sim_prm" / "roadmap_prm.npz").write_bytes(b"left by an interrupted run")
    with pytest.raises(SystemExit, match="--resume"):
        main(TINY + ["--planners", "prm", "--trials", "1", "--workers", "1", "--out", str(out)])
    assert not (out / "trials.jsonl").exists() or (out / "trials.jsonl").stat().st_size == 0


def test_sigterm_stops_the_worker_processes(tmp_path):
    """Terminating vistamp-bench (pkill) must not leave workers running on (and writing state) without it."""
    out = tmp_path / "t"
    cmd = [sys.executable, "-m", "vistamp_ros.benchmark.cli", *TINY, "--planners", "fov_rrt", "--trials", "400",
           "--workers", "1", "--out", str(out)]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    try:
        deadline = time.monotonic() + 120
        trials = out / "trials.jsonl"
        while not (trials.exists() and trials.stat().st_size > 0):  # a worker is running trials
            assert proc.poll() is None and time.monotonic() < deadline, "the run ended before a trial was written"
            time.sleep(0.2)
        proc.send_signal(signal.SIGTERM)
        assert proc.wait(timeout=60) == 128 + signal.SIGTERM
        deadline = time.monotonic() + 20
        while True:  # every process of the run's session (workers, resource tracker) is gone
            try:
                os.killpg(proc.pid, 0)
            except ProcessLookupError:
                break
            assert time.monotonic() < deadline, "processes of the benchmark outlived it"
            time.sleep(0.2)
        assert len(_records(out)) < 400
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)


def test_headline_results_need_a_clean_tree(tmp_path, monkeypatch):
    """Writing into docs/results from a tree with modified or untracked files is refused (exit 2, the files
    named) unless --allow-dirty; other output directories are never refused."""
    from vistamp_ros.benchmark import cli, machine

    monkeypatch.setattr(machine, "_git", lambda *a: " M vistamp_ros/planning/session.py\n?? notes.txt" if a[0] == "status"
                        else "0" * 40)
    assert machine.headline_problem(tmp_path / "anywhere") is None
    problem = machine.headline_problem(machine.REPO / "docs" / "results" / "new_run")
    assert "2 files are modified or untracked (vistamp_ros/planning/session.py, notes.txt)" in problem
    assert cli.main(["--experiment", "sim", "--out", str(machine.REPO / "docs" / "results" / "new_run")]) == 2
    assert not (machine.REPO / "docs" / "results" / "new_run").exists()
    monkeypatch.setattr(machine, "_git", lambda *a: "" if a[0] == "status" else "0" * 40)
    assert machine.headline_problem(machine.REPO / "docs" / "results" / "new_run") is None
