#!/usr/bin/env python3
"""The command line's work-precision times against the peers of a `nonstiff` bench run.

Runs `tangent study work-precision` on AREN and PLEI (the bench's rtol sweep, every
adaptive explicit method), reads each method's time at errors 1e-6 and 1e-8 off its
Pareto front exactly as `benches/common` does (log-log interpolation, no
extrapolation), and divides the best by the fastest peer's time in the bench report
`target/nonstiff.json` (run `cargo bench --bench nonstiff` just before, on the same
machine, so that both see the same spell of it).

    python3 tools/cli_vs_peers.py [path/to/tangent] [path/to/nonstiff.json]
"""

import json
import math
import subprocess
import sys

METHODS = "bs3,rkf45,cash-karp,dopri5,tsit5,vern7,vern9,dop853,adams"
PEERS = ("ode_solvers-dopri5", "ode_solvers-dop853", "diffsol-tsit45")
RTOLS = ",".join(f"1e-{k}" for k in range(3, 13))


def time_at(points, target):
    """Seconds at error `target` on the Pareto front of (error, seconds) points."""
    pts = sorted((p for p in points if p[0] > 0 and math.isfinite(p[0])), key=lambda p: p[1])
    front = []
    for p in pts:
        if not front or p[0] < front[-1][0]:
            front.append(p)
    if front and front[0][0] <= target:
        return front[0][1]
    for (e0, t0), (e1, t1) in zip(front, front[1:]):
        if e0 >= target >= e1:
            f = (math.log(target) - math.log(e0)) / (math.log(e1) - math.log(e0))
            return math.exp(math.log(t0) + f * (math.log(t1) - math.log(t0)))
    return None


def main():
    exe = sys.argv[1] if len(sys.argv) > 1 else "target/release/tangent"
    report = sys.argv[2] if len(sys.argv) > 2 else "target/nonstiff.json"
    with open(report) as f:
        runs = json.load(f)["runs"]
    print(f"{'problem':<8} {'error':>6} {'CLI best':<10} {'ms':>8} {'fastest peer':<20} {'ms':>8} {'ratio':>6}")
    for problem in ("aren", "plei"):
        out = subprocess.run(
            [exe, "study", "work-precision", "--problem", problem, "--methods", METHODS,
             "--rtols", RTOLS, "--format", "json"],
            check=True, capture_output=True, text=True,
        ).stdout
        cli = {}
        for r in json.loads(out)["runs"]:
            if r["status"] == "ok":
                cli.setdefault(r["method"], []).append((r["error"], r["wall_seconds"]))
        peers = {}
        for r in runs:
            if r["problem"] == problem and r["solver"] in PEERS and r["status"] == "ok":
                peers.setdefault(r["solver"], []).append((r["error"], r["wall_seconds"]))
        for target in (1e-6, 1e-8):
            best, peer = (
                min(((t, m) for m, t in ((m, time_at(p, target)) for m, p in runs.items())
                     if t is not None), default=None)
                for runs in (cli, peers)
            )
            if best and peer:
                print(f"{problem:<8} {target:>6.0e} {best[1]:<10} {best[0] * 1e3:>8.4f} "
                      f"{peer[1]:<20} {peer[0] * 1e3:>8.4f} {best[0] / peer[0]:>6.2f}")


if __name__ == "__main__":
    main()
