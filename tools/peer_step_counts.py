#!/usr/bin/env python3
"""Extract the peers' step and f-evaluation counts on AREN and PLEI from the peer
harness's results (shared/peers/results/anchors.json) into the CSV that
ode/tests/suite/step_counts.rs compares Tangent's counts with.

    python3 tools/peer_step_counts.py ../shared/peers/results/anchors.json \
        > ode/tests/data/peer_step_counts.csv
"""
import json
import sys

SOLVERS = ["ode_solvers-dopri5", "ode_solvers-dop853", "scipy-RK45", "scipy-DOP853"]
PROBLEMS = ["AREN", "PLEI"]


def main(path):
    data = json.load(open(path))
    meta = data["meta"]
    print("# Step counts of independent Dormand-Prince implementations on AREN and PLEI,")
    print("# atol = rtol, integrating from 0 to exactly t1 (no output in between).")
    print("# steps: accepted steps; rejected: rejected steps; nfev: f evaluations.")
    print("# Source: the peer harness of shared/peers (ode_solvers 0.6.2, scipy 1.17),")
    print(f"# run of {meta['generated']} (./run_all.sh); extracted by")
    print("#   python3 tools/peer_step_counts.py ../shared/peers/results/anchors.json")
    print("solver,problem,rtol,steps,rejected,nfev")
    rows = [r for r in data["runs"]
            if r["solver"] in SOLVERS and r["problem"] in PROBLEMS and r["status"] == "ok"]
    rows.sort(key=lambda r: (SOLVERS.index(r["solver"]), PROBLEMS.index(r["problem"]), -r["rtol"]))
    for r in rows:
        assert r["atol"] == r["rtol"], r
        print(f"{r['solver']},{r['problem']},{r['rtol']:g},{r['steps']},{r['rejected']},{r['nfev']}")


if __name__ == "__main__":
    main(sys.argv[1])
