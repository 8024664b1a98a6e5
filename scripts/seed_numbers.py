#!/usr/bin/env python3
"""The numbers docs/seed-case.md quotes, from a run of cases/decompression_1d.toml:
front position at 10 us, mass-mean velocity at 100 us, the largest K from particles and from
the interpolant at 100 us and 10 ms, the stage changes of one probe particle, and the layer's
momentum over time.
Usage: seed_numbers.py OUT_DIR [PROBE_INDEX]"""
import csv
import json
import os
import sys

import h5py
import numpy as np

P1, PA, LENGTH = 1.519875e7, 101325.0, 0.05


def first(d):
    return d[:, 0] if d.ndim == 2 else d[:]


def main(out, probe=2):
    f = h5py.File(os.path.join(out, "snapshots.h5"), "r")
    snaps = {float(f["snapshots"][k].attrs["time"]): f["snapshots"][k] for k in f["snapshots"]}

    def at(t):
        best = min(snaps, key=lambda s: abs(s - t))
        return snaps[best] if abs(best - t) <= 0.01 * t else None

    summary = json.load(open(os.path.join(out, "summary.json")))
    print(f"status {summary['status']}, reached t = {summary['t_reached']:.6g} s, "
          f"{summary['steps']} steps, {summary['wall_seconds']:.0f} s wall")
    if summary["status"] != "ok":
        print("  failure:", summary.get("failure"))
    g = at(1e-5)
    if g is not None:
        x, p = first(g["x"]), g["p"][:]
        order = np.argsort(x)
        x, p = x[order], p[order]
        fallen = np.nonzero(p < P1 - 0.05 * (P1 - PA))[0]
        front = LENGTH - x[fallen[0]] if len(fallen) else float("nan")
        print(f"10 us: front (p fallen by 5% of the jump) {100 * front:.4f} cm from the free boundary")
        print(f"10 us: max K particles {g['K'][:].max():.4g}, interpolated {g['K_interp'][:].max():.4g}")
    for t, label in ((1e-4, "100 us"), (1e-2, "10 ms")):
        g = at(t)
        if g is None:
            continue
        m, v = g["m"][:], first(g["v"])
        print(f"{label}: mass-mean velocity {np.sum(m * v) / np.sum(m):.4f} m/s; max K particles "
              f"{g['K'][:].max():.4g} (particle {int(np.argmax(g['K'][:]))}), interpolated "
              f"{g['K_interp'][:].max():.4g}; stages 1/2/3: "
              + "/".join(str(int(np.sum(g['stage'][:] == s))) for s in (1, 2, 3)))
    with open(os.path.join(out, "stages.csv")) as s:
        rows = [r for r in csv.DictReader(s) if int(r["particle"]) == probe]
    for r in rows:
        print(f"particle {probe}: {r['from']} -> {r['to']} at {1e6 * float(r['t']):.2f} us, "
              f"K {float(r['K_before']):.4f} -> {float(r['K_after']):.4f}, "
              f"p {float(r['p_before']):.4g} -> {float(r['p_after']):.4g} Pa")
    with open(os.path.join(out, "stages.csv")) as s:
        allrows = list(csv.DictReader(s))
    jumps = [abs(float(r["K_after"]) - float(r["K_before"])) for r in allrows
             if r["from"] == "1" and r["to"] == "2"]
    if jumps:
        print(f"stage 1 -> 2: {len(jumps)} switches, |jump of K| at most {max(jumps):.3g}")
    print(f"stage 2 -> 3: {sum(1 for r in allrows if r['from'] == '2' and r['to'] == '3')}, "
          f"3 -> 2: {sum(1 for r in allrows if r['from'] == '3' and r['to'] == '2')}")
    d = np.genfromtxt(os.path.join(out, "probes.csv"), delimiter=",", names=True)
    line = []
    for t in (1e-3, 2e-3, 4e-3, 5e-3, 6e-3, 8e-3, 9e-3, 9.5e-3, 1e-2):
        i = int(np.argmin(abs(d["t"] - t)))
        if abs(d["t"][i] - t) < 1e-6:
            line.append(f"{1e3 * t:g} ms {d['momentum'][i]:.1f}")
    print("momentum (N s/m^2): " + ", ".join(line))
    e = sum(d[k] for k in d.dtype.names if k.startswith("E_")) - d["W_ambient"]
    rises = np.diff(e)
    print(f"energy budget {e[0]:.1f} -> {e[-1]:.1f} J/m^2; largest rise between rows "
          f"{max(rises.max(), 0) / e[0]:.2e} of E0")


if __name__ == "__main__":
    main(sys.argv[1], int(sys.argv[2]) if len(sys.argv) > 2 else 2)
