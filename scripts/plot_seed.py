#!/usr/bin/env python3
"""The six figures of the seed scene (model.md §5) from a run of cases/decompression_1d.toml:
snapshots at 10 us, 100 us and 10 ms from snapshots.h5, figure 6 from probes.csv (a probe
particle near the wall) with its stage changes from stages.csv.
Usage: plot_seed.py OUT_DIR [PROBE_INDEX]; writes OUT_DIR/figures/seed_figN.png."""
import csv
import os
import sys

import h5py
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

ATM = 101325.0


def snapshots(out):
    """{time: group name} of every snapshot."""
    f = h5py.File(os.path.join(out, "snapshots.h5"), "r")
    return f, {float(f["snapshots"][k].attrs["time"]): k for k in f["snapshots"]}


def nearest(snaps, t):
    times = sorted(snaps)
    best = min(times, key=lambda s: abs(s - t))
    return best if abs(best - t) <= 0.01 * t else None


def first(d):
    """A field as a 1D array: vectors are stored N x dim (their x component)."""
    return d[:, 0] if d.ndim == 2 else d[:]


def save(fig, out, n):
    path = os.path.join(out, "figures", f"seed_fig{n}.png")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    print(f"plot_seed: wrote {path}")


def main(out, probe=None):
    os.makedirs(os.path.join(out, "figures"), exist_ok=True)
    f, snaps = snapshots(out)
    g10, g100, g10ms = (nearest(snaps, t) for t in (1e-5, 1e-4, 1e-2))

    if g10 is not None:
        g = f["snapshots"][snaps[g10]]
        x = 100 * first(g["x"])
        fig, ax = plt.subplots(figsize=(7, 4))
        ax.plot(x, g["p"][:] / ATM, lw=1, label="medium p")
        ax.plot(x, g["p_gas"][:] / ATM, lw=1, ls="--", label="gas p_g")
        ax.set(xlabel="x (cm)", ylabel="pressure (atm)",
               title=f"1: pressure of the medium and of the gas, t = {g10 * 1e6:g} us")
        ax.legend()
        save(fig, out, 1)
        fig, ax = plt.subplots(figsize=(7, 4))
        ax.plot(x, g["K"][:], lw=1)
        ax.set(xlabel="x (cm)", ylabel="K", yscale="log",
               title=f"2: gas concentration, t = {g10 * 1e6:g} us")
        save(fig, out, 2)

    if g100 is not None:
        g = f["snapshots"][snaps[g100]]
        x = 100 * first(g["x"])
        fig, ax = plt.subplots(figsize=(7, 4))
        ax.plot(x, g["K"][:], ".", ms=2, label="particle values K_i")
        ax.plot(x, g["K_interp"][:], lw=1, label="interpolated K~(x_i)")
        ax.set(xlabel="x (cm)", ylabel="K", yscale="log",
               title=f"3: K, particle and interpolated values, t = {g100 * 1e6:g} us")
        ax.legend()
        save(fig, out, 3)
        fig, ax = plt.subplots(figsize=(7, 4))
        ax.plot(x, first(g["v"]), lw=1)
        ax.set(xlabel="x (cm)", ylabel="velocity (m/s)",
               title=f"4: velocity, t = {g100 * 1e6:g} us")
        save(fig, out, 4)

    if g10ms is not None:
        g = f["snapshots"][snaps[g10ms]]
        fig, ax = plt.subplots(figsize=(7, 4))
        ax.plot(100 * first(g["x"]), g["K"][:], ".", ms=3)
        ax.set(xlabel="x (cm)", ylabel="K", title=f"5: K per particle, t = {g10ms * 1e3:g} ms")
        save(fig, out, 5)

    probes_path = os.path.join(out, "probes.csv")
    data = np.genfromtxt(probes_path, delimiter=",", names=True)
    ks = [n for n in data.dtype.names if n.startswith("K_") and not n.startswith("K_interp")]
    if ks:
        name = f"K_{probe}" if probe is not None else ks[min(1, len(ks) - 1)]
        index = int(name.split("_")[1])
        fig, ax = plt.subplots(figsize=(7, 4))
        ax.plot(1e3 * data["t"], data[name], lw=1, label=f"particle {index}")
        with open(os.path.join(out, "stages.csv")) as s:
            for row in csv.DictReader(s):
                if int(row["particle"]) == index:
                    t = 1e3 * float(row["t"])
                    ax.axvline(t, color="gray", ls=":", lw=1)
                    ax.annotate(f"{row['from']}->{row['to']}", (t, float(row["K_after"])),
                                fontsize=8)
        ax.set(xlabel="t (ms)", ylabel="K",
               title="6: K(t) of a particle near the wall, stage changes marked")
        ax.legend()
        save(fig, out, 6)


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "out/decompression_1d",
         int(sys.argv[2]) if len(sys.argv) > 2 else None)
