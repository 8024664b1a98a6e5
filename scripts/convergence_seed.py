#!/usr/bin/env python3
"""How much figures 1-4 of the seed scene change with the spacing: for each run of
scripts/convergence_seed.sh, the L1 difference (over the layer, in Eulerian x) of p, v and K at
10 us and 100 us from the finest run, relative to the pressure jump, the plateau velocity
(10 m/s) and the largest K of the finest run. Usage: convergence_seed.py OUT"""
import os
import sys

import h5py
import numpy as np


def profiles(path, t):
    with h5py.File(os.path.join(path, "snapshots.h5"), "r") as f:
        for k in f["snapshots"]:
            g = f["snapshots"][k]
            if abs(g.attrs["time"] - t) < 1e-3 * t:
                return g["x"][:, 0], {n: g[n][:] if g[n].ndim == 1 else g[n][:, 0]
                                      for n in ("p", "v", "K")}
    raise KeyError(t)


def main(out):
    runs = sorted((int(d[1:]), os.path.join(out, d)) for d in os.listdir(out) if d.startswith("L"))
    finest_n, finest = runs[-1]
    scale = {"p": 1.519875e7 - 101325.0, "v": 10.0}
    print(f"| particles | t (us) | L1(p)/jump | L1(v)/10 m/s | L1(K)/max K |  (against {finest_n})")
    print("| --- | --- | --- | --- | --- |")
    for t in (1e-5, 1e-4):
        xf, ff = profiles(finest, t)
        lo, hi = max(xf.min(), 0.0), xf.max()
        grid = np.linspace(lo, hi, 20000)
        for n, path in runs[:-1]:
            x, f = profiles(path, t)
            row = []
            for name in ("p", "v", "K"):
                a = np.interp(grid, x, f[name])
                b = np.interp(grid, xf, ff[name])
                s = scale.get(name, np.abs(ff["K"]).max())
                row.append(np.trapz(np.abs(a - b), grid) / (hi - lo) / s)
            print(f"| {n} | {t * 1e6:g} | " + " | ".join(f"{r:.2e}" for r in row) + " |")


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "out/convergence")
