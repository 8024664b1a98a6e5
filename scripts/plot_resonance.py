#!/usr/bin/env python3
"""Response curve of a driven bubble from the sweep.csv of `bubbly run` on a bubble scene with a
list of frequencies (cases/driven_keller_miksis.toml). Debian's python3 with numpy and matplotlib.

    plot_resonance.py --frequencies N [F_MIN F_MAX]     # print N log-spaced frequencies (TOML)
    plot_resonance.py --curve DIR [--points DIR] [--long DIR DIR] [--linear DIR] -o FIG.png

--curve: the driven sweep drawn as a line; --points: the same scene at fewer frequencies drawn as
markers (the case as committed); --long: two longer runs of the sweep at different tolerances,
whose disagreement marks where the motion is too sensitive to be predicted (shaded); --linear: a
small-amplitude sweep, drawn below with the linear resonance frequency of its scene.toml."""
import argparse
import csv
import math
import os
import tomllib

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np


def load_sweep(folder):
    with open(os.path.join(folder, "sweep.csv")) as f:
        rows = [r for r in csv.DictReader(f) if r["status"] == "ok"]
    f = np.array([float(r["frequency"]) for r in rows])
    ratio = np.array([float(r["R_max_over_R0"]) for r in rows])
    with open(os.path.join(folder, "scene.toml"), "rb") as s:
        scene = tomllib.load(s)
    return f, ratio, scene


def linear_resonance(scene):
    """Minnaert's frequency with surface tension and vapour (Brennen, Cavitation and Bubble
    Dynamics, 1995, ch. 4): omega0^2 = [3 gamma p_g0 - 2 sigma/R0] / (rho R0^2), the gas in
    equilibrium, p_g0 = p_inf + 2 sigma/R0 - p_v."""
    b = scene["bubble"]
    R0, sigma, p_v = b["R0"], b.get("sigma", 0.0), b["p_v"]
    p_g0 = b["p_gas0"] if b["p_gas0"] >= 0 else b["p_inf"] + 2 * sigma / R0 - p_v
    w2 = (3 * b["gamma"] * p_g0 - 2 * sigma / R0) / (b["rho_l"] * R0**2)
    return math.sqrt(w2) / (2 * math.pi)


def kilo(f):
    return f / 1e3


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--frequencies", nargs="+", type=float, metavar=("N", "F"))
    ap.add_argument("--curve")
    ap.add_argument("--points")
    ap.add_argument("--long", nargs=2)
    ap.add_argument("--linear")
    ap.add_argument("-o", "--output", default="resonance.png")
    a = ap.parse_args()

    if a.frequencies:
        n = int(a.frequencies[0])
        lo, hi = (a.frequencies[1:3] if len(a.frequencies) >= 3 else (2e4, 1e6))
        print("[" + ", ".join(f"{x:.6g}" for x in np.geomspace(lo, hi, n)) + "]")
        return
    if not a.curve:
        ap.error("--curve DIR is required")

    f, ratio, scene = load_sweep(a.curve)
    b = scene["bubble"]
    f0 = linear_resonance(scene)
    panels = 2 if a.linear else 1
    fig, axes = plt.subplots(panels, 1, figsize=(7.5, 4.2 * panels), sharex=True, squeeze=False)
    ax = axes[0][0]
    if a.long:
        fl, rl, sl = load_sweep(a.long[0])
        fm, rm, _ = load_sweep(a.long[1])
        if len(fl) == len(fm) and np.all(fl == fm):
            bad = np.abs(rl / rm - 1) > 1e-6
            for k in np.flatnonzero(bad):
                lo = fl[k - 1] if k > 0 else fl[k]
                hi = fl[k + 1] if k + 1 < len(fl) else fl[k]
                ax.axvspan(kilo(math.sqrt(lo * fl[k])), kilo(math.sqrt(hi * fl[k])),
                           color="0.88", lw=0)
            ax.plot([], [], "s", color="0.88",
                    label=f"t_end = {sl['t_end'] * 1e6:g} μs: two tolerances differ by > 1e-6")
        ax.plot(kilo(fl), rl, ".", ms=2.5, color="0.55",
                label=f"t_end = {sl['t_end'] * 1e6:g} μs, last "
                      f"{sl['bubble']['window_periods'] / min(fl) * 1e6:g} μs")
    ax.plot(kilo(f), ratio, "-", lw=1.2, color="C0",
            label=f"t_end = {scene['t_end'] * 1e6:g} μs, last "
                  f"{b['window_periods'] / min(f) * 1e6:g} μs")
    if a.points:
        fp, rp, _ = load_sweep(a.points)
        ax.plot(kilo(fp), rp, "o", ms=3.5, mfc="none", color="C3",
                label=f"the same, at the case's {len(fp)} frequencies")
    for m, name in ((1, "f0"), (0.5, "f0/2"), (2, "2 f0")):
        ax.axvline(kilo(m * f0), color="k", ls=":", lw=0.8)
        ax.text(kilo(m * f0), 0.97, f" {name}", transform=ax.get_xaxis_transform(), va="top",
                fontsize=8)
    ax.set_xscale("log")
    ax.set_ylabel("R_max / R0")
    ax.set_title(f"{b['law']}, R0 = {b['R0'] * 1e6:g} μm, p_inf = {b['p_inf'] / 1e5:g} bar, "
                 f"p_amplitude = {b['p_amplitude'] / 1e5:g} bar", fontsize=10)
    ax.legend(fontsize=8, loc="upper right", bbox_to_anchor=(1.0, 0.9))
    ax.grid(True, which="both", lw=0.3)

    if a.linear:
        fl, rl, sl = load_sweep(a.linear)
        ax2 = axes[1][0]
        ax2.plot(kilo(fl), rl - 1, "-", lw=1.2, color="C2",
                 label=f"p_amplitude = {sl['bubble']['p_amplitude']:g} Pa, t_end = "
                       f"{sl['t_end'] * 1e6:g} μs")
        f0l = linear_resonance(sl)
        ax2.axvline(kilo(f0l), color="k", ls=":", lw=0.8)
        ax2.text(kilo(f0l), 0.97, f" f0 = {kilo(f0l):.1f} kHz", transform=ax2.get_xaxis_transform(),
                 va="top", fontsize=8)
        ax2.set_yscale("log")
        ax2.set_ylabel("R_max / R0 - 1")
        ax2.legend(fontsize=8, loc="upper left")
        ax2.grid(True, which="both", lw=0.3)
    axes[-1][0].set_xlabel("driving frequency (kHz)")
    fig.tight_layout()
    fig.savefig(a.output, dpi=130)
    print(f"wrote {a.output}; linear resonance f0 = {f0:.1f} Hz")


if __name__ == "__main__":
    main()
