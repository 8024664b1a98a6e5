#!/usr/bin/env python3
"""Speed against accuracy of the bubble ODE integrators, from the JSON of
`bubbly bench ode --systems N --benchmark_format=json --benchmark_out=FILE` (one file or several,
e.g. CVODE on a smaller batch). Prints the Markdown table of docs/performance.md and the cost
ratio at equal accuracy; draws the error in R against the time per system. Debian's python3 with
numpy and matplotlib.

    plot_ode_bench.py [-o FIG.png] [--accuracy 1e-6] RESULT.json...

Where one integrator and tolerance appear in several files, the largest batch is used in the
table and the plot; the others are drawn as hollow markers (the cost per system does not depend
on the batch size: each system is integrated alone)."""
import argparse
import json
import math
import re

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

NAME = re.compile(r"ode/(?P<method>[a-z0-9]+)/(?P<kind>rtol|steps):(?P<value>[0-9.e+-]+)/n:(?P<n>\d+)")
MARKERS = {"dopri5": "o", "rosenbrock": "s", "cvode": "^", "rk4": "D"}


def load(paths):
    rows = []
    for path in paths:
        with open(path) as f:
            data = json.load(f)
        for b in data["benchmarks"]:
            m = NAME.match(b["name"])
            if not m or b.get("aggregate_name", "median") != "median":
                continue
            rows.append({
                "method": m["method"], "kind": m["kind"], "value": float(m["value"]),
                "n": int(m["n"]), "per_system": b["s_per_system"], "wall": b["real_time"],
                "unit": b["time_unit"], "steps": b["steps"], "rejected": b["rejected"],
                "rhs": b["rhs_evals"], "jac": b["jac_evals"], "error": b["max_rel_err_R"],
                "failures": b["failures"],
            })
    return rows


def best_rows(rows):
    """The largest batch for each (method, setting); the others."""
    best = {}
    for r in rows:
        key = (r["method"], r["kind"], r["value"])
        if key not in best or r["n"] > best[key]["n"]:
            best[key] = r
    chosen = sorted(best.values(), key=lambda r: (list(MARKERS).index(r["method"])
                                                  if r["method"] in MARKERS else 9,
                                                  -r["value"] if r["kind"] == "rtol" else r["value"]))
    others = [r for r in rows if all(r is not c for c in chosen)]
    return chosen, others


def cost_at(rows, method, accuracy):
    """Time per system at the given error: the first setting (loosest) that reaches it, and the
    log-log interpolation between the two settings that bracket it."""
    pts = [r for r in rows if r["method"] == method]
    pts.sort(key=lambda r: r["per_system"])
    first = next((r for r in pts if r["error"] <= accuracy), None)
    interp = None
    for a, b in zip(pts, pts[1:]):
        if a["error"] > accuracy >= b["error"]:
            s = math.log(a["error"] / accuracy) / math.log(a["error"] / b["error"])
            interp = a["per_system"] * (b["per_system"] / a["per_system"]) ** s
    return first, interp


def fitted_slope(rows, method, lo=1e-12, hi=1e-5):
    pts = [r for r in rows if r["method"] == method and r["kind"] == "rtol" and lo <= r["value"] <= hi]
    if len(pts) < 3:
        return None
    x = np.log([r["value"] for r in pts])
    y = np.log([r["error"] for r in pts])
    return float(np.polyfit(x, y, 1)[0])


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("results", nargs="+")
    ap.add_argument("-o", "--output", default="ode_tradeoff.png")
    ap.add_argument("--accuracy", type=float, default=1e-6)
    a = ap.parse_args()
    rows, others = best_rows(load(a.results))

    print("| integrator | rtol or steps | systems | wall (s) | time per system (ms) | steps | "
          "rejected | RHS evals | Jacobians | error in R |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    unit = {"ns": 1e-9, "us": 1e-6, "ms": 1e-3, "s": 1.0}
    for r in rows:
        setting = f"{r['value']:.0e}" if r["kind"] == "rtol" else f"{int(r['value'])} steps"
        print(f"| {r['method']} | {setting} | {r['n']:.0e} | {r['wall'] * unit[r['unit']]:.2f} | "
              f"{r['per_system'] * 1e3:.4f} | {r['steps']:.0f} | {r['rejected']:.0f} | "
              f"{r['rhs']:.0f} | {r['jac']:.0f} | {r['error']:.2e} |")

    print(f"\nAt equal accuracy {a.accuracy:g} in R (time per system):")
    costs = {}
    for method in MARKERS:
        first, interp = cost_at(rows, method, a.accuracy)
        if first is None:
            continue
        setting = f"rtol {first['value']:.0e}" if first["kind"] == "rtol" else f"{int(first['value'])} steps"
        costs[method] = (first["per_system"], interp)
        print(f"- {method}: {first['per_system'] * 1e3:.3f} ms at {setting} (error "
              f"{first['error']:.2e}); interpolated to {a.accuracy:g}: "
              + (f"{interp * 1e3:.3f} ms" if interp else "-"))
    if "cvode" in costs:
        for method, (first, interp) in costs.items():
            if method == "cvode":
                continue
            c_first, c_interp = costs["cvode"]
            print(f"- cvode / {method}: {c_first / first:.1f} (first tolerance reaching it), "
                  + (f"{c_interp / interp:.1f} (interpolated)" if interp and c_interp else "-"))
    for method in ("dopri5", "rosenbrock", "cvode"):
        s = fitted_slope(rows, method)
        if s is not None:
            print(f"- fitted slope of log(error) against log(rtol), rtol 1e-12 ... 1e-5, {method}: {s:.2f}")

    fig, ax = plt.subplots(figsize=(7, 5))
    for method, marker in MARKERS.items():
        pts = [r for r in rows if r["method"] == method]
        if not pts:
            continue
        pts.sort(key=lambda r: r["per_system"])
        n = sorted({r["n"] for r in pts})
        line, = ax.plot([r["per_system"] for r in pts], [r["error"] for r in pts], "-" + marker,
                        ms=5, label=f"{method} (batch of {', '.join(f'{v:.0e}' for v in n)})")
        for r in pts:
            txt = f"{r['value']:.0e}" if r["kind"] == "rtol" else f"{int(r['value'])}"
            ax.annotate(txt, (r["per_system"], r["error"]), textcoords="offset points",
                        xytext=(4, 3), fontsize=6, color=line.get_color())
        extra = [r for r in others if r["method"] == method]
        if extra:
            ax.plot([r["per_system"] for r in extra], [r["error"] for r in extra], marker,
                    ms=7, mfc="none", color=line.get_color(),
                    label=f"{method}, batch of {extra[0]['n']:.0e}")
    ax.axhline(a.accuracy, color="k", ls=":", lw=0.8)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("time per system, one core (s)")
    ax.set_ylabel("largest relative error in R at 10 μs")
    ax.set_title("rho-frozen IKW particle over 10 μs (labels: rtol, or rk4 steps)", fontsize=10)
    ax.grid(True, which="both", lw=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(a.output, dpi=130)
    print(f"\nwrote {a.output}")


if __name__ == "__main__":
    main()
