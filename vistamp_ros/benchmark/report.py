"""summary.md (Table II / Table III layout, phase times, kernels, machine), amortized.png, success_vs_budget.png.

Everything is recomputed from the files of the output directory, so ``vistamp-bench --report --out DIR``
regenerates the reports of a finished or interrupted run.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from vistamp_ros.benchmark import stats as S
from vistamp_ros.planning.registry import is_roadmap_planner

ORDER: dict[str, list[str]] = {}  # experiment -> planners in the order they were asked for (set from run.json)


def read_records(path: Path) -> list[dict]:
    """Every complete line of a trials.jsonl (a torn last line is ignored)."""
    out = []
    if not path.exists():
        return out
    for line in path.read_text().splitlines():
        try:
            out.append(json.loads(line))
        except json.JSONDecodeError:
            continue
    return out


def _f(x, digits: int = 2) -> str:
    return "–" if x is None else f"{x:.{digits}f}"


def _load(path: Path) -> dict:
    try:
        return json.loads(path.read_text())
    except (OSError, json.JSONDecodeError):
        return {}


def experiments_in(records: list[dict]) -> list[str]:
    out: list[str] = []
    for r in records:
        if r["experiment"] not in out:
            out.append(r["experiment"])
    return out


def table2(records: list[dict], experiment: str) -> list[str]:
    """Markdown lines laid out like the paper's Table II (success %, time over successful trials)."""
    per = S.by_planner(records, experiment, ORDER.get(experiment))
    names = S.groups([r for v in per.values() for r in v])
    head = ["Algorithm", "n", "All %"] + [f"{g.capitalize()} %" for g in names] + [
        "Mean ± std (s)", "Med. (s)", "Min. (s)", "Max. (s)", "Cost / success (s)", f"Med. after {S.AMORTIZE_AFTER} (s)"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for planner, recs in per.items():
        row = S.planner_row(recs, names)
        t = row["time"]
        mean = "–" if t["mean"] is None else f"{t['mean']:.2f} ± {t['std']:.2f}"
        amort = _f(row["median_after"]) if is_roadmap_planner(planner) else ""
        cells = [planner, str(row["n"]), _f(row["success_all"], 1)]
        cells += [f"{_f(row['success_groups'][g], 1)} ({row['n_groups'][g]})" for g in names]
        cells += [mean, _f(t["median"]), _f(t["min"]), _f(t["max"]), _f(row["cost_per_success"]), amort]
        lines.append("| " + " | ".join(cells) + " |")
    return lines


def table3(records: list[dict], experiment: str) -> list[str]:
    """Table III layout: one success-rate row over the planners (plus counts)."""
    per = S.by_planner(records, experiment, ORDER.get(experiment))
    planners = list(per)
    lines = ["| | " + " | ".join(planners) + " |", "|---|" + "---|" * len(planners)]
    lines.append("| Suc. rate (%) | " + " | ".join(_f(S.rate(per[p]), 0) for p in planners) + " |")
    lines.append("| solved / trials | " + " | ".join(
        f"{sum(r['success'] for r in per[p])} / {len(per[p])}" for p in planners) + " |")
    lines.append("| median time of successes (s) | " + " | ".join(
        _f(S.time_stats(per[p])["median"]) for p in planners) + " |")
    lines.append("| cost per success (s; failures at the cap) | " + " | ".join(
        _f(S.cost_per_success(per[p])) for p in planners) + " |")
    return lines


def phase_table(records: list[dict], experiment: str) -> list[str]:
    """Where the time goes: mean seconds per trial by phase, and mean counters, per planner."""
    per = S.by_planner(records, experiment, ORDER.get(experiment))
    means = {p: S.phase_means(r) for p, r in per.items()}
    phases = sorted({k for m in means.values() for k in m["phases"]})
    counters = [c for c in ("state_checks", "edge_checks", "fov_checks", "ik_calls", "goals_found", "tree_nodes")
                if any(c in m["counters"] for m in means.values())]
    head = ["planner", "time/trial"] + phases + counters + ["roadmap (last)"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for p, m in means.items():
        last = per[p][-1].get("roadmap") or {}
        rm = f"{last.get('nodes')} n / {last.get('edges')} e" if last else ""
        cells = [p, _f(m["planning_time"], 3)] + [_f(m["phases"].get(k), 3) for k in phases]
        cells += [_f(m["counters"].get(c), 0) for c in counters] + [rm]
        lines.append("| " + " | ".join(cells) + " |")
    return lines


def speedup_table(records: list[dict], experiment: str, reference: str = "ompl_rrtconnect") -> list[str]:
    """Each planner's median against ``reference``'s on the trials both solved, and the ratio of their costs per
    success over all trials (empty without the reference)."""
    per = S.by_planner(records, experiment, ORDER.get(experiment))
    if reference not in per:
        return []
    ref_cost = S.cost_per_success(per[reference])
    lines = [f"Speed-up over {reference} (median time on the trials both solved; cost per success over all "
             "trials, failures at the cap):", "",
             f"| planner | trials both solved | median (s) | {reference} median (s) | speed-up | cost / success (s) | "
             f"{reference} cost / success (s) | cost ratio |", "|---|---|---|---|---|---|---|---|"]
    for p, recs in per.items():
        if p == reference:
            continue
        s = S.paired_speedup(recs, per[reference])
        ratio = "–" if s["speedup"] is None else f"{s['speedup']:.1f}×"
        cost = S.cost_per_success(recs)
        cost_ratio = "–" if cost is None or ref_cost is None or cost <= 0 else f"{ref_cost / cost:.1f}×"
        lines.append(f"| {p} | {s['n']} | {_f(s['median'], 3)} | {_f(s['reference_median'], 3)} | {ratio} | "
                     f"{_f(cost, 3)} | {_f(ref_cost, 3)} | {cost_ratio} |")
    return lines + [""]


def ompl_references(records: list[dict], experiment: str) -> list[str]:
    """The OMPL peers of an experiment (``ompl_*`` names, ranges included), the speed-up tables' references."""
    return [p for p in S.by_planner(records, experiment, ORDER.get(experiment)) if p.startswith("ompl_")]


def status_table(records: list[dict], experiment: str) -> list[str]:
    per = S.by_planner(records, experiment, ORDER.get(experiment))
    lines = ["| planner | statuses | over cap | unverified successes |", "|---|---|---|---|"]
    for p, recs in per.items():
        counts: dict[str, int] = {}
        for r in recs:
            counts[r["status"]] = counts.get(r["status"], 0) + 1
        over = sum(not r["within_cap"] for r in recs)
        unver = sum(r["status"] == "SUCCESS" and not r["verified"] for r in recs)
        lines.append(f"| {p} | " + ", ".join(f"{k} {v}" for k, v in sorted(counts.items())) + f" | {over} | {unver} |")
    return lines


def kernel_table(kernels: dict) -> list[str]:
    head = kernels.get("headline", {})
    lines = ["| kernel | value |", "|---|---|"]
    for k, v in head.items():
        lines.append(f"| {k} | {v:,.3g} |" if isinstance(v, float) else f"| {k} | {v} |")
    return lines


# matplotlib's default cycle has 10 colours; past them the line style tells the series apart.
COLOURS = 10
LINE_STYLES = ("-", "--", ":", "-.")


def _legend(ax, n_series: int) -> None:
    """Inside the axes for a few series; beside them (outside, right) for many, where it would hide the curves."""
    if n_series <= 6:
        ax.legend()
    else:
        ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize="small", frameon=False)


def _line_style(i: int) -> str:
    return LINE_STYLES[(i // COLOURS) % len(LINE_STYLES)]


def _figure(plt, series: dict[str, dict]):
    """One panel per experiment of ``series`` (experiment -> planner -> records); wider and taller when the legend
    goes beside the axes (``_legend``)."""
    n_series = max(map(len, series.values()), default=0)
    width, height = (6, 4) if n_series <= 6 else (9.5, max(4.0, 0.21 * n_series + 0.6))
    n = max(1, len(series))
    return plt.subplots(1, n, figsize=(width * n, height), squeeze=False)


def plot_amortized(records: list[dict], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.ticker import MaxNLocator

    series = {exp: {p: recs for p, recs in S.by_planner(records, exp, ORDER.get(exp)).items()
                    if is_roadmap_planner(p)} for exp in experiments_in(records)}
    fig, axes = _figure(plt, series)
    for ax, (exp, per) in zip(axes[0], series.items()):
        for i, (p, recs) in enumerate(per.items()):
            cum = S.cumulative_runtime(recs)
            ax.plot(np.arange(1, len(cum) + 1), cum, marker=".", label=p, linestyle=_line_style(i))
        ax.set(title=f"{exp}: amortized runtime (PRM variants)", xlabel="queries", ylabel="cumulative runtime (s)")
        ax.xaxis.set_major_locator(MaxNLocator(integer=True))
        ax.grid(alpha=0.3)
        if per:
            _legend(ax, len(per))
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_success_vs_budget(records: list[dict], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    series = {exp: S.by_planner(records, exp, ORDER.get(exp)) for exp in experiments_in(records)}
    fig, axes = _figure(plt, series)
    for ax, (exp, per) in zip(axes[0], series.items()):
        cap = max(r["time_limit"] for recs in per.values() for r in recs)
        budgets = np.linspace(0.0, cap, 400)
        for i, (p, recs) in enumerate(per.items()):
            ax.step(budgets, 100 * S.solved_within(recs, budgets), where="post", label=p, linestyle=_line_style(i))
        ax.set(title=f"{exp}: solved within t", xlabel="time budget t (s)", ylabel="trials solved (%)",
               xlim=(0, cap), ylim=(0, 100))
        ax.grid(alpha=0.3)
        _legend(ax, len(per))
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def summary_markdown(out: Path, records: list[dict]) -> str:
    run, mach, kern = _load(out / "run.json"), _load(out / "machine.json"), _load(out / "kernels.json")
    specs = {e["name"]: e for e in run.get("experiments", [])}
    ORDER.update({name: list(e.get("planners", [])) for name, e in specs.items()})
    lines = ["# vistamp-bench summary", ""]
    start = mach.get("start", {})
    if start:
        end = mach.get("end", {})
        lines += [f"Machine: {start.get('cpu_model')}, {start.get('cores')} cores; load average at start "
                  f"{_f(start.get('loadavg', [None])[0])}, at end {_f(end.get('loadavg', [None])[0])}; "
                  f"python {start.get('python')}, numpy {start.get('numpy')}, ompl {start.get('ompl')}; "
                  f"commit {str(start.get('git_commit'))[:10]} ({start.get('git_dirty_files')} files modified).",
                  f"Command: `{' '.join(run.get('argv', []))}`; wall time {_f(run.get('wall_time'), 0)} s.", ""]
    lines += [("Starts: every planner the same start state per trial (`--same-starts`: the random valid start)."
               if run.get("same_starts") else
               "Starts (the paper's protocol): roadmap planners from random valid states, with the roadmap "
               "aggregated over the trials; the RRTs and OMPL peers from the scene's fixed start."), ""]
    lines += ["Success = verified SUCCESS (exact meshes + reference visibility, re-checked by the harness) within "
              "the cap. Times in seconds over successful trials (sample std). Groups show rate (trials).", ""]
    for exp in experiments_in(records):
        spec = specs.get(exp, {})
        lines += [f"## {exp}: {spec.get('scene', '')} / {spec.get('robot', '')}, cap "
                  f"{spec.get('time_limit', '')} s, alpha {run.get('alpha', '')}", ""]
        lines += (table3(records, exp) if spec.get("kind") == "cell" else []) + [""]
        lines += table2(records, exp) + [""]
        for reference in ompl_references(records, exp):
            lines += speedup_table(records, exp, reference)
        lines += ["Statuses:", ""] + status_table(records, exp) + ["", "Where the time "
                  "goes (mean s per trial; build_* = VI-tree / VIR construction, counted in the trial that "
                  "built it):", ""] + phase_table(records, exp) + [""]
    tasks = run.get("tasks", {})
    if tasks:
        lines += ["## tasks (one worker process each)", "", "| task | setup (s) | elapsed (s) | session events |",
                  "|---|---|---|---|"]
        for key, t in tasks.items():
            ready, done = t.get("ready", {}), t.get("done", {})
            lines.append(f"| {key} | {_f(ready.get('setup_time'), 1)} | {_f(done.get('elapsed'), 0)} | "
                         f"{'; '.join(done.get('events', ready.get('events', [])))} |")
        lines.append("")
    for c in run.get("crashes", []):
        lines.append(f"**Worker crash**: {c['task']} exit code {c['exitcode']} after {c['trials_done']} of "
                     f"{c['trials_planned']} trials {c.get('error', '')}")
    if kern:
        lines += ["", f"## kernels: {kern.get('robot_name')} / {kern.get('scene_name')}", ""] + kernel_table(kern)
    return "\n".join(lines) + "\n"


def write_reports(out: str | Path) -> list[Path]:
    out = Path(out)
    records = read_records(out / "trials.jsonl")
    paths = [out / "summary.md"]
    paths[0].write_text(summary_markdown(out, records))
    if records:
        plot_amortized(records, out / "amortized.png")
        plot_success_vs_budget(records, out / "success_vs_budget.png")
        paths += [out / "amortized.png", out / "success_vs_budget.png"]
    return paths
