#!/usr/bin/env python3
"""Figures of the liquid release (cases/liquid_release_1d.toml): velocity and pressure against
the distance from the initial free boundary, each snapshot beside the exact simple wave of the
Tait law (model.md §5). Usage: plot_release.py OUT_DIR; writes OUT_DIR/figures/*.png."""
import os
import sys
import tomllib

import h5py
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np


def exact_velocity(d, t, c1, c_out, n):
    """Velocity at distance d from the initial free boundary (into the liquid) at time t."""
    xi = -d / t
    c = np.clip((2 * c1 - (n - 1) * xi) / (n + 1), c_out, c1)
    return 2 * (c1 - c) / (n - 1)


def main(out):
    with open(os.path.join(out, "scene.toml"), "rb") as f:
        scene = tomllib.load(f)
    eos, sph = scene["eos"], scene["sph"]
    n, rho0, c0, p_ref = eos["n"], eos["rho0"], eos["c0"], eos["p_ref"]
    B = rho0 * c0**2 / n
    rho1 = rho0 * (1 + (sph["p_initial"] - p_ref) / B) ** (1 / n)
    rho_a = rho0 * (1 + (sph["p_ambient"] - p_ref) / B) ** (1 / n)
    c1 = c0 * (rho1 / rho0) ** ((n - 1) / 2)
    c_out = c0 * (rho_a / rho0) ** ((n - 1) / 2)
    length = sph["length"]
    figures = os.path.join(out, "figures")
    os.makedirs(figures, exist_ok=True)
    fig, (ax_v, ax_p) = plt.subplots(2, 1, figsize=(7, 7), sharex=True)
    with h5py.File(os.path.join(out, "snapshots.h5"), "r") as f:
        for name in sorted(f["snapshots"]):
            g = f["snapshots"][name]
            t = g.attrs["time"]
            if t <= 0:
                continue
            d = length - g["x"][:, 0]
            label = f"{t * 1e6:g} μs"
            line, = ax_v.plot(100 * d, g["v"][:, 0], lw=1.2, label=f"SPH {label}")
            dd = np.linspace(-0.002, length, 4000)
            ax_v.plot(100 * dd, exact_velocity(dd, t, c1, c_out, n), "k--", lw=0.8)
            ax_p.plot(100 * d, g["p"][:] / 101325.0, lw=1.2, color=line.get_color(), label=label)
    ax_v.plot([], [], "k--", lw=0.8, label="exact simple wave")
    ax_v.set_ylabel("velocity (m/s)")
    ax_v.legend(fontsize=8)
    ax_p.set_ylabel("pressure (atm)")
    ax_p.set_xlabel("distance from the initial free boundary (cm)")
    ax_v.set_xlim(-0.1, 100 * length)
    ax_v.set_title(f"{scene.get('name', '')}: release of a Tait liquid, "
                   f"{len(g['x'])} particles")
    fig.tight_layout()
    path = os.path.join(figures, "release.png")
    fig.savefig(path, dpi=130)
    print(f"plot_release: wrote {path}")


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "out/liquid_release_1d")
