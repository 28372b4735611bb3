#!/usr/bin/env python3
"""Measure a running planner_node as an integrator would: its UDP sockets with and without the loopback profile,
a burst of concurrent requests (sent / answered), and its memory over a few hundred mixed requests (every
planner, VIR included, and bad ones).

    .venv/bin/python scripts/measure_node_load.py [--requests 300] [--out docs/results/node_load/run.json]

Starts its own planner_node processes (ur5_cell, a scratch cache_dir) on a leased ROS_DOMAIN_ID, loopback only.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "test"))

from ros import helpers as H  # noqa: E402  (the test helpers: Peer, PlannerProcess, make_request)
from ros.test_dds_exposure import udp_sockets  # noqa: E402  (the socket reader the exposure test uses)

HOME = [0.0, -1.5708, 1.5708, -1.5708, -1.5708, 0.0]


def rss_mb(pid: int) -> float:
    for line in open(f"/proc/{pid}/status"):
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) / 1024.0
    return float("nan")


def start(env, log, cache, name):
    params = {"scene": "ur5_cell", "robot": "ur5_fixed", "cache_dir": str(cache), "prebuild": False,
              "autosave_period": 0.0, "fov_aperture_deg": 30.0}
    proc = H.PlannerProcess(env, log, params)
    peer = H.Peer(int(env["ROS_DOMAIN_ID"]), name)
    assert peer.wait_for_service(90.0), proc.output()
    return proc, peer


def cell_targets(rng, n):
    """Balls on and above the cell's table (some unreachable or unseeable: a realistic mix)."""
    c = np.column_stack([rng.uniform(0.3, 1.0, n), rng.uniform(-0.5, 0.5, n), rng.uniform(0.8, 1.5, n)])
    return c, rng.uniform(0.05, 0.15, n)


def main() -> int:
    from vistamp_ros.planning.status import Status
    from vistamp_ros.ros.selftest import DomainLease, ros_env

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--requests", type=int, default=300)
    ap.add_argument("--out", default="")
    args = ap.parse_args()
    lease = DomainLease()
    env = ros_env(lease.domain_id)
    tmp = Path(tempfile.mkdtemp(prefix="vistamp_load_"))
    def git(*cmd) -> str:
        return subprocess.run(["git", "-C", str(ROOT), *cmd], capture_output=True, text=True).stdout.strip()

    report = {"machine": f"{platform.node()} {platform.machine()} {os.cpu_count()} cores",
              "commit": git("rev-parse", "--short", "HEAD"),
              "dirty": bool(git("status", "--porcelain", "--untracked-files=no"))}
    os.environ["ROS_DOMAIN_ID"] = str(lease.domain_id)

    # 1. sockets: Fast DDS's defaults (an empty profile file) against the loopback profile
    empty = tmp / "empty_profile.xml"
    empty.write_text('<?xml version="1.0"?><dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">'
                     "<profiles/></dds>")
    for label, extra in (("default_profile", {"FASTRTPS_DEFAULT_PROFILES_FILE": str(empty)}), ("loopback", {})):
        proc, peer = start({**env, **extra}, tmp / f"{label}.log", tmp / f"cache_{label}", f"sock_{label}")
        time.sleep(1.0)
        socks = udp_sockets(proc.proc.pid)
        report[f"udp_sockets_{label}"] = sorted({f"{a}:{p}" for a, p in socks})
        report[f"udp_addresses_{label}"] = sorted({a for a, _ in socks})
        peer.close()
        proc.terminate()

    # 2. a burst, then mixed requests, on one node
    proc, peer = start(env, tmp / "load.log", tmp / "cache_load", "load_main")
    pid = proc.proc.pid
    report["rss_mb_start"] = rss_mb(pid)
    clients = [H.Peer(lease.domain_id, f"burst_{k}") for k in range(4)]
    assert all(c.wait_for_service() for c in clients)
    rng = np.random.default_rng(0)
    centres, radii = cell_targets(rng, 20)
    futures = [clients[i % 4].call_async(H.make_request(center=tuple(centres[i]), radius=float(radii[i]), start=HOME,
                                                        names=H.UR, planner="fov_rrt", seed=i, time_limit=0.3))
               for i in range(20)]
    t0 = time.monotonic()
    while time.monotonic() - t0 < 300 and not all(f.done() for f in futures):
        time.sleep(0.1)
    report["burst"] = {"clients": 4, "sent": len(futures), "answered": sum(f.done() for f in futures),
                       "seconds": round(time.monotonic() - t0, 2)}
    for c in clients:
        c.close()

    planners = ["fov_prm", "fov_rrt", "prm", "rrt", "vir"]
    centres, radii = cell_targets(rng, args.requests)
    codes: dict[str, int] = {}
    rss_trace = []
    t_first_vir = None
    for i in range(args.requests):
        planner = planners[i % len(planners)]
        bad = i % 10 == 9
        req = H.make_request(center=tuple(centres[i]), radius=0.0 if bad else float(radii[i]), start=HOME,
                             names=H.UR, planner=planner, seed=i, time_limit=2.0)
        t = time.monotonic()
        resp = peer.call(req, timeout=120.0)
        if planner == "vir" and t_first_vir is None and not bad:
            t_first_vir = time.monotonic() - t
            report["rss_mb_after_first_vir"] = rss_mb(pid)
        codes[Status(resp.result_code).name] = codes.get(Status(resp.result_code).name, 0) + 1
        if i % 25 == 0:
            rss_trace.append((i, round(rss_mb(pid), 1)))
    report.update(requests=args.requests, result_codes=codes, first_vir_request_s=round(t_first_vir, 2),
                  rss_mb_end=rss_mb(pid), rss_trace=rss_trace)
    peer.close()
    report["exit_code"] = proc.terminate()
    out = proc.output()
    report["vir_build_log"] = [line for line in out.splitlines() if "VIR clusters" in line][:3]
    print(json.dumps(report, indent=1))
    if args.out:
        Path(args.out).parent.mkdir(parents=True, exist_ok=True)
        Path(args.out).write_text(json.dumps(report, indent=1) + "\n")
    lease.release()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
