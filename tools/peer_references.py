#!/usr/bin/env python3
"""Write the reference data the tests rely on from the peer harness's reference.json
(shared/peers/reference.json): a header on each BRUSS2D end-value file, and
ode/data/references.md with every other problem's reference end values and how well
the independent solvers agree with them.

    python3 tools/peer_references.py ../shared/peers/reference.json
"""
import json
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def main(path):
    data = json.load(open(path))
    probs = data["problems"]
    for n in (16, 32, 64):
        p = probs[f"BRUSS2D_{n}"]
        checks = ", ".join(
            f"{s} at rtol {c['rtol']:g}: {c['mixed_digits']} digits"
            for s, c in p["checks"].items() if s != "scipy-Radau")
        out = ROOT / "ode" / "data" / f"bruss2d_{n}.txt"
        values = [v for v in p["y_ref"]]
        with open(out, "w") as f:
            f.write(f"# BRUSS2D N = {n}: y(t = {p['t1']:g}), {len(values)} values (u then v, row-major).\n")
            f.write(f"# Source: {p['ref_source']} (the peer harness, python/reference.py);\n")
            f.write(f"# agreement: {checks}.\n")
            f.write("# Written by: python3 tools/peer_references.py ../shared/peers/reference.json\n")
            for v in values:
                f.write(f"{v!r}\n")
    lines = [
        "# Reference end values",
        "",
        "The end values the tests and benches compare against, as the peer harness",
        "(`shared/peers/reference.json`, `python/reference.py`) computed and checked them.",
        "Error measure: `max_i |y_i − ref_i| / (|ref_i| + η)` with η = atol/rtol.",
        "Written by `python3 tools/peer_references.py ../shared/peers/reference.json`.",
        "",
    ]
    for name, p in probs.items():
        if name.startswith("BRUSS2D"):
            lines.append(f"- **{name}**: t1 = {p['t1']:g}, n = {p['n']}, η = {p['eta']:g}; "
                         f"values in `ode/data/bruss2d_{round((p['n'] / 2) ** 0.5)}.txt`; source {p['ref_source']}.")
            continue
        agree = "; ".join(f"{s} (rtol {c['rtol']:g}) {c['mixed_digits']} digits"
                          for s, c in p["checks"].items())
        lines.append(f"## {name}")
        lines.append("")
        lines.append(f"t1 = {p['t1']!r}, n = {p['n']}, η = {p['eta']:g}; source: {p['ref_source']}.")
        lines.append("")
        lines.append("```text")
        for v in p["y_ref"]:
            lines.append(repr(v))
        lines.append("```")
        lines.append("")
        lines.append(f"Agreement: {agree}.")
        lines.append("")
    (ROOT / "ode" / "data" / "references.md").write_text("\n".join(lines) + "\n")


if __name__ == "__main__":
    main(sys.argv[1])
