"""Tangent from Python against SciPy's solve_ivp, side by side in one run.

For AREN, VDPOL (mu = 1000) and ROBER, every solver sweeps rtol over decades
(atol = eta * rtol), and its achieved error at the end point,
err = max_i |y_i - ref_i| / (|ref_i| + eta) (the peers harness's measure), is set
against the median time of a solve. Time at err 1e-6 comes from log-log interpolation
on each solver's Pareto front (no extrapolation). Tangent runs twice: with the same
Python callables SciPy gets, and with the equations as text.

    python python/bench.py [--quick] [--out FILE]

Writes a table to stdout and the figures to target/python-bench.json.
"""

import argparse
import json
import math
import os
import pathlib
import statistics
import time

# One BLAS thread, set before numpy loads: numpy's OpenBLAS threads otherwise spin on
# the other core after each BLAS call, taking time from whichever solve runs next. Every
# solver here is single-threaded, so this only steadies the measurement.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np  # noqa: E402
from scipy.integrate import solve_ivp as scipy_solve_ivp  # noqa: E402

from tangent_ode import solve_ensemble, solve_ivp  # noqa: E402

MU = 0.012277471
AREN_T = 17.0652165601579625588917206249
AREN_Y0 = [0.994, 0.0, 0.0, -2.00158510637908252240537862224]


def aren(t, y):
    mup = 1.0 - MU
    d1 = ((y[0] + MU) ** 2 + y[1] ** 2) ** 1.5
    d2 = ((y[0] - mup) ** 2 + y[1] ** 2) ** 1.5
    return [y[2], y[3],
            y[0] + 2 * y[3] - mup * (y[0] + MU) / d1 - MU * (y[0] - mup) / d2,
            y[1] - 2 * y[2] - mup * y[1] / d1 - MU * y[1] / d2]


AREN_TEXT = [
    "y1' = v1", "y2' = v2",
    "v1' = y1 + 2*v2 - mup*(y1 + mu)/((y1 + mu)^2 + y2^2)^1.5 - mu*(y1 - mup)/((y1 - mup)^2 + y2^2)^1.5",
    "v2' = y2 - 2*v1 - mup*y2/((y1 + mu)^2 + y2^2)^1.5 - mu*y2/((y1 - mup)^2 + y2^2)^1.5",
]


def vdpol(t, y):
    # y'' - mu (1 - y^2) y' + y = 0, mu = 1000 (Hairer & Wanner II's unscaled form).
    return [y[1], 1000.0 * (1 - y[0] ** 2) * y[1] - y[0]]


def vdpol_jac(t, y):
    return [[0.0, 1.0], [-2000.0 * y[0] * y[1] - 1.0, 1000.0 * (1 - y[0] ** 2)]]


def rober(t, y):
    return [-0.04 * y[0] + 1e4 * y[1] * y[2],
            0.04 * y[0] - 1e4 * y[1] * y[2] - 3e7 * y[1] ** 2,
            3e7 * y[1] ** 2]


def rober_jac(t, y):
    return [[-0.04, 1e4 * y[2], 1e4 * y[1]],
            [0.04, -1e4 * y[2] - 6e7 * y[1], -1e4 * y[1]],
            [0.0, 6e7 * y[1], 0.0]]


PROBLEMS = {
    "AREN": dict(fun=aren, jac=None, text=AREN_TEXT, params={"mu": MU, "mup": 1 - MU},
                 span=(0.0, AREN_T), y0=AREN_Y0, eta=1.0, ref=np.array(AREN_Y0),
                 scipy=["RK45", "DOP853", "LSODA"],
                 tangent=["dop853", "vern9", "tsit5", "adams"]),
    "VDPOL": dict(fun=vdpol, jac=vdpol_jac, text=["x' = v", "v' = 1000*(1 - x^2)*v - x"],
                  params={}, span=(0.0, 3000.0), y0=[2.0, 0.0], eta=1.0, ref=None,
                  scipy=["Radau", "BDF", "LSODA"], tangent=["radau5", "bdf", "rodas5p"]),
    "ROBER": dict(fun=rober, jac=rober_jac,
                  text=["y1' = -0.04*y1 + 1e4*y2*y3", "y2' = 0.04*y1 - 1e4*y2*y3 - 3e7*y2^2",
                        "y3' = 3e7*y2^2"],
                  params={}, span=(0.0, 1e11), y0=[1.0, 0.0, 0.0], eta=1e-6,
                  ref=np.array([0.2083340149701255e-07, 0.8333360770334713e-13,
                                0.9999999791665050]),
                  scipy=["Radau", "BDF", "LSODA"], tangent=["radau5", "bdf", "rodas5p"]),
}


def vdpol_reference():
    """VDPOL mu = 1000 at t = 3000 from two codes at rtol 1e-13, which must agree."""
    p = PROBLEMS["VDPOL"]
    a = solve_ivp(p["text"], p["span"], p["y0"], method="radau5", rtol=1e-13, atol=1e-13)
    b = scipy_solve_ivp(vdpol, p["span"], p["y0"], method="Radau", rtol=1e-13, atol=1e-13,
                        jac=vdpol_jac)
    ya, yb = a.y[:, -1], b.y[:, -1]
    agree = float(np.max(np.abs(ya - yb) / (np.abs(ya) + 1.0)))
    return ya, agree


def timed(call, budget):
    """Median time of `call` (one warm-up), within about `budget` seconds."""
    t = time.perf_counter()
    res = call()
    first = time.perf_counter() - t
    reps = max(1, min(50, int(budget / max(first, 1e-6))))
    if first > budget:
        return first, res, 1
    times = []
    for _ in range(reps):
        t = time.perf_counter()
        call()
        times.append(time.perf_counter() - t)
    return statistics.median(times), res, reps


def error(y, ref, eta):
    return float(np.max(np.abs(y - ref) / (np.abs(ref) + eta)))


def sweep(name, p, solver, method, rtols, budget, limit):
    points = []
    jac = {} if p["jac"] is None else {"jac": p["jac"]}
    for rtol in rtols:
        atol = p["eta"] * rtol
        if solver == "scipy":
            call = lambda: scipy_solve_ivp(p["fun"], p["span"], p["y0"], method=method,  # noqa: E731
                                           rtol=rtol, atol=atol, **jac)
        elif solver == "tangent":
            call = lambda: solve_ivp(p["fun"], p["span"], p["y0"], method=method,  # noqa: E731
                                     rtol=rtol, atol=atol, **jac)
        else:
            call = lambda: solve_ivp(p["text"], p["span"], p["y0"], method=method,  # noqa: E731
                                     rtol=rtol, atol=atol, params=p["params"])
        secs, res, reps = timed(call, budget)
        if res.status != 0:
            continue
        points.append(dict(rtol=rtol, err=error(res.y[:, -1], p["ref"], p["eta"]),
                           ms=secs * 1e3, nfev=int(res.nfev), reps=reps))
        if secs > limit:
            break
    return points


def time_at(points, target):
    """Log-log interpolation on the Pareto front; None when the target is not bracketed."""
    front, best = [], math.inf
    for q in sorted(points, key=lambda q: q["ms"]):
        if q["err"] < best:
            front.append(q)
            best = q["err"]
    for a, b in zip(front, front[1:]):
        if a["err"] >= target >= b["err"]:
            if a["err"] == b["err"]:
                return a["ms"]
            w = math.log(a["err"] / target) / math.log(a["err"] / b["err"])
            return math.exp(math.log(a["ms"]) + w * math.log(b["ms"] / a["ms"]))
    if front and front[0]["err"] <= target:
        return front[0]["ms"]
    return None


def ensemble_scaling(budget):
    """10,000 Lorenz solves (r from 20 to 30) on one thread and on two: the speed-up,
    and whether the results are the same bits."""
    lorenz = ["x' = s*(y - x)", "y' = x*(r - z) - y", "z' = x*y - b*z"]
    params = {"s": 10.0, "r": np.linspace(20.0, 30.0, 10_000), "b": 8.0 / 3.0}
    run = lambda threads: solve_ensemble(lorenz, (0.0, 10.0), [1.0, 1.0, 1.0],  # noqa: E731
                                         params=params, rtol=1e-8, atol=1e-10,
                                         threads=threads)
    t1, one, _ = timed(lambda: run(1), 4 * budget)
    t2, two, _ = timed(lambda: run(2), 4 * budget)
    same = bool(np.array_equal(one.y, two.y) and np.array_equal(one.nfev, two.nfev))
    print(f"\nensemble: 10,000 Lorenz solves: 1 thread {t1 * 1e3:.1f} ms, 2 threads "
          f"{t2 * 1e3:.1f} ms: {t1 / t2:.2f}x; bitwise identical: {same}")
    return dict(ms_1=t1 * 1e3, ms_2=t2 * 1e3, speedup=t1 / t2, identical=same)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true", help="fewer repeats (a smoke run)")
    ap.add_argument("--out", default=str(pathlib.Path(__file__).resolve().parents[1] / "target" / "python-bench.json"))
    args = ap.parse_args()
    budget, limit = (0.05, 1.0) if args.quick else (0.5, 4.0)
    ref, agree = vdpol_reference()
    PROBLEMS["VDPOL"]["ref"] = ref
    print(f"VDPOL mu=1000 reference y(3000) = {ref.tolist()} (radau5 and SciPy Radau at rtol 1e-13 agree to {agree:.1e})")
    rtols = [10.0 ** -k for k in range(3, 13)]
    out = {"date": time.strftime("%Y-%m-%d"), "target": 1e-6, "problems": {}}
    target = 1e-6
    for name, p in PROBLEMS.items():
        rows = {}
        for solver, methods in (("scipy", p["scipy"]), ("tangent", p["tangent"]), ("text", p["tangent"])):
            for m in methods:
                pts = sweep(name, p, solver, m, rtols, budget, limit)
                rows[f"{solver}:{m}"] = dict(points=pts, ms_at_target=time_at(pts, target))
        best = {}
        for kind in ("scipy", "tangent", "text"):
            cand = [(v["ms_at_target"], k) for k, v in rows.items()
                    if k.startswith(kind + ":") and v["ms_at_target"] is not None]
            best[kind] = min(cand) if cand else (None, None)
        ratio = lambda k: (best["scipy"][0] / best[k][0]) if best[k][0] and best["scipy"][0] else None  # noqa: E731
        out["problems"][name] = dict(rows=rows, best=best, speedup_callbacks=ratio("tangent"),
                                     speedup_text=ratio("text"))
        print(f"\n{name}: time (ms) at err {target:g}")
        for k, v in rows.items():
            ms = v["ms_at_target"]
            print(f"  {k:18s} {'-' if ms is None else f'{ms:10.3f}'}")
        sc, sb = ratio("tangent"), ratio("text")
        print(f"  fastest SciPy {best['scipy'][1]}; Tangent callbacks {best['tangent'][1]}: "
              f"{'-' if sc is None else f'{sc:.1f}x'} faster; text {best['text'][1]}: "
              f"{'-' if sb is None else f'{sb:.0f}x'} faster")
    out["ensemble"] = ensemble_scaling(budget)
    path = pathlib.Path(args.out)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(".tmp")
    tmp.write_text(json.dumps(out, indent=1))
    tmp.replace(path)
    print(f"\nwrote {path}")


if __name__ == "__main__":
    main()
