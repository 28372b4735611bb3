"""Statistics of trial records (the dicts of trials.jsonl), as reported in summary.md.

Conventions (paper Sec. V: "all reported runtimes correspond exclusively to successful trials"):

* success = verified SUCCESS within the time cap (``record["success"]``); rates are over all recorded trials of
  the planner (per group: over that group's trials);
* time statistics over successful trials only: mean, sample standard deviation (ddof = 1; 0 for one trial),
  median, min, max of ``planning_time``;
* "per-query median after 50 queries" (PRM variants): the median planning time of the successful trials at
  positions >= 50 of the planner's trial sequence (trial order), None when there are not more than 50 trials;
* amortised runtime: cumulative ``planning_time`` of all trials (failures at their time) in trial order;
* speed-up over a reference planner (issue #5: "median, same trials, same run"): the ratio of the reference's
  median time to the planner's, both over the trials that BOTH solved.
"""

from __future__ import annotations

from collections import defaultdict

import numpy as np

AMORTIZE_AFTER = 50


def by_planner(records: list[dict], experiment: str, order: list[str] | None = None) -> dict[str, list[dict]]:
    """Records of one experiment per planner, each sorted by trial; planners in ``order`` first, then the others
    in order of first appearance."""
    out: dict[str, list[dict]] = defaultdict(list)
    for r in records:
        if r["experiment"] == experiment:
            out[r["planner"]].append(r)
    names = [p for p in (order or []) if p in out] + [p for p in out if p not in (order or [])]
    return {k: sorted(out[k], key=lambda r: r["trial"]) for k in names}


def groups(records: list[dict]) -> list[str]:
    """Group names in order of first appearance by trial index."""
    seen: list[str] = []
    for r in sorted(records, key=lambda r: r["trial"]):
        if r["group"] not in seen:
            seen.append(r["group"])
    return seen


def rate(records: list[dict]) -> float | None:
    return 100.0 * sum(bool(r["success"]) for r in records) / len(records) if records else None


def time_stats(records: list[dict]) -> dict:
    t = np.array([r["planning_time"] for r in records if r["success"]], dtype=float)
    if len(t) == 0:
        return {"n": 0, "mean": None, "std": None, "median": None, "min": None, "max": None}
    return {"n": int(len(t)), "mean": float(t.mean()), "std": float(t.std(ddof=1)) if len(t) > 1 else 0.0,
            "median": float(np.median(t)), "min": float(t.min()), "max": float(t.max())}


def cost_per_success(records: list[dict]) -> float | None:
    """What a user pays per solved query: the planning time of every trial, a failure counted at its cap
    (``time_limit``), over the number of successes (None without one)."""
    solved = sum(bool(r["success"]) for r in records)
    if not solved:
        return None
    total = sum(r["planning_time"] if r["success"] else max(r["planning_time"], r.get("time_limit", 0.0))
                for r in records)
    return float(total) / solved


def median_after(records: list[dict], k: int = AMORTIZE_AFTER) -> float | None:
    seq = sorted(records, key=lambda r: r["trial"])
    if len(seq) <= k:
        return None
    t = [r["planning_time"] for r in seq[k:] if r["success"]]
    return float(np.median(t)) if t else None


def planner_row(records: list[dict], group_names: list[str]) -> dict:
    """One Table II row: success all / per group, time statistics, amortised median."""
    return {
        "n": len(records),
        "success_all": rate(records),
        "success_groups": {g: rate([r for r in records if r["group"] == g]) for g in group_names},
        "n_groups": {g: sum(r["group"] == g for r in records) for g in group_names},
        "time": time_stats(records),
        "cost_per_success": cost_per_success(records),
        "median_after": median_after(records),
    }


def cumulative_runtime(records: list[dict]) -> np.ndarray:
    seq = sorted(records, key=lambda r: r["trial"])
    return np.cumsum([r["planning_time"] for r in seq])


def paired_speedup(records: list[dict], reference: list[dict]) -> dict:
    """Median time of ``reference`` over the median time of ``records``, on the trials both solved (by index)."""
    mine = {r["trial"]: r["planning_time"] for r in records if r["success"]}
    ref = {r["trial"]: r["planning_time"] for r in reference if r["success"]}
    both = sorted(set(mine) & set(ref))
    if not both:
        return {"n": 0, "median": None, "reference_median": None, "speedup": None}
    med, ref_med = float(np.median([mine[i] for i in both])), float(np.median([ref[i] for i in both]))
    return {"n": len(both), "median": med, "reference_median": ref_med,
            "speedup": ref_med / med if med > 0 else None}


def solved_within(records: list[dict], budgets: np.ndarray) -> np.ndarray:
    """Fraction of the trials solved (successfully) in at most t seconds, for each t of ``budgets``."""
    t = np.sort([r["planning_time"] for r in records if r["success"]])
    return np.searchsorted(t, budgets, side="right") / max(len(records), 1)


def phase_means(records: list[dict]) -> dict:
    """Mean seconds per trial of every phase (``time_*``) and build (``build_*``, over all trials), plus counters."""
    n = max(len(records), 1)
    phases: dict[str, float] = defaultdict(float)
    counters: dict[str, float] = defaultdict(float)
    for r in records:
        for k, v in r.get("phase_times", {}).items():
            phases[k] += v / n
        for k, v in r.get("build_times", {}).items():
            phases[f"build_{k}"] += v / n
        for k, v in r.get("counters", {}).items():
            if isinstance(v, (int, float)):
                counters[k] += v / n
    return {"planning_time": float(np.mean([r["planning_time"] for r in records])) if records else 0.0,
            "phases": dict(phases), "counters": dict(counters)}
