#!/usr/bin/python3
"""SPH against the Lagrangian grid on the seed scene (docs/grid-solver.md).

Reads DIR/sph_N and DIR/grid_N (scripts/compare_grid_sph.sh) for every N present and prints,
per snapshot time, the L1 differences of p and v, relative to the pressure jump p1 - pa and to
the equilibrium plateau velocity 11.28 m/s (model.md §5), leaving out the first mm at the free
boundary, with the observed orders under refinement; draws DIR/compare_grid_sph.png.

The grid is interpolated onto the SPH particles (their Eulerian positions): p linearly through
the cell centres, v through the nodes (the wall node at x = 0, v = 0, included); each particle
weighs its volume m/rho. The same comparison as tests/test_grid.cpp.
"""
import math
import pathlib
import sys

import h5py
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

P1, PA, V_PLATEAU, LENGTH, EXCLUDED = 1.519875e7, 101325.0, 11.28, 0.05, 1e-3


def snapshots(run):
    """{time in us (rounded): snapshot group} of one run's snapshots.h5."""
    f = h5py.File(run / "snapshots.h5", "r")
    return {round(float(g.attrs["time"]) * 1e6, 6): g for g in (f["snapshots"][k] for k in f["snapshots"])}


def grid_nodes(g):
    return (np.concatenate([[0.0], g["x_node"][:]]), np.concatenate([[0.0], g["v_node"][:]]))


def difference(s, g):
    """(L1 p / (p1 - pa), L1 v / plateau) of one pair of snapshots, and the pointwise ones."""
    xs, vs, ps = s["x"][:, 0], s["v"][:, 0], s["p"][:]
    w = s["m"][:] / s["rho"][:]
    xn, vn = grid_nodes(g)
    dp = ps - np.interp(xs, g["x"][:, 0], g["p"][:])
    dv = vs - np.interp(xs, xn, vn)
    keep = xs <= LENGTH - EXCLUDED
    volume = w[keep].sum()
    return ((np.abs(dp) * w)[keep].sum() / volume / (P1 - PA),
            (np.abs(dv) * w)[keep].sum() / volume / V_PLATEAU, xs, dp, dv)


def fitted_order(ns, errs):
    return np.polyfit(np.log(1.0 / np.asarray(ns, float)), np.log(errs), 1)[0]


def main():
    out = pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else "out/compare_grid_sph")
    ns = sorted(int(p.name.split("_")[1]) for p in out.glob("sph_*") if (out / f"grid_{p.name[4:]}").is_dir())
    if not ns:
        sys.exit(f"no sph_N / grid_N pairs in {out}")
    runs = {n: (snapshots(out / f"sph_{n}"), snapshots(out / f"grid_{n}")) for n in ns}
    times = sorted(runs[ns[0]][0])
    table = {(n, t): difference(runs[n][0][t], runs[n][1][t]) for n in ns for t in times}
    print("| N (L/N) | t (us) | L1(p) / (p1 - pa) | L1(v) / 11.28 m/s |")
    print("| --- | --- | --- | --- |")
    for n in ns:
        for t in times:
            d = table[(n, t)]
            print(f"| {n} | {t:g} | {100 * d[0]:.3f}% | {100 * d[1]:.3f}% |")
    print()
    print("observed order of the difference, p / v: between successive N; fitted over all")
    for t in times:
        ep = [table[(n, t)][0] for n in ns]
        ev = [table[(n, t)][1] for n in ns]
        steps = ", ".join(
            f"{ns[k]}->{ns[k + 1]}: {math.log(ep[k] / ep[k + 1]) / math.log(ns[k + 1] / ns[k]):.2f} / "
            f"{math.log(ev[k] / ev[k + 1]) / math.log(ns[k + 1] / ns[k]):.2f}"
            for k in range(len(ns) - 1))
        fit = f"{fitted_order(ns, ep):.2f} / {fitted_order(ns, ev):.2f}" if len(ns) > 1 else "-"
        print(f"t = {t:g} us: {steps}; fitted {fit}")

    # How far each solver still is from its own finest run: on a uniform sample of [0, L - 1 mm].
    if len(ns) > 1:
        print()
        print(f"each solver against its own N = {ns[-1]} run, L1 of p / v as above:")
        xe = np.linspace(0.0, LENGTH - EXCLUDED, 20001)

        def sampled(kind, g):
            if kind == "sph":
                return np.interp(xe, g["x"][:, 0], g["p"][:]), np.interp(xe, g["x"][:, 0], g["v"][:, 0])
            xn, vn = grid_nodes(g)
            return np.interp(xe, g["x"][:, 0], g["p"][:]), np.interp(xe, xn, vn)

        for index, kind in enumerate(("sph", "grid")):
            for n in ns[:-1]:
                cells = []
                for t in times:
                    p, v = sampled(kind, runs[n][index][t])
                    p_ref, v_ref = sampled(kind, runs[ns[-1]][index][t])
                    cells.append(f"{t:g} us: {100 * np.abs(p - p_ref).mean() / (P1 - PA):.3f}% / "
                                 f"{100 * np.abs(v - v_ref).mean() / V_PLATEAU:.3f}%")
                print(f"{kind:4s} N = {n:5d}: " + ", ".join(cells))

    # verification.md's point check: v 2 mm inside the initial free boundary at 10 us (the
    # equilibrium simple wave gives 11.28 m/s).
    if 10.0 in times:
        print()
        print("v at x = L - 2 mm, 10 us (m/s): " + ", ".join(
            f"N = {n}: SPH {np.interp(LENGTH - 2e-3, runs[n][0][10.0]['x'][:, 0], runs[n][0][10.0]['v'][:, 0]):.3f}, "
            f"grid {np.interp(LENGTH - 2e-3, *grid_nodes(runs[n][1][10.0])):.3f}" for n in ns))

    t = times[-1]
    shown = [n for n in (1000, ns[-1]) if n in ns] or ns[-1:]
    fig, ax = plt.subplots(3, 1, figsize=(9, 10), sharex=True)
    for n in dict.fromkeys(shown):
        s, g = runs[n][0][t], runs[n][1][t]
        ax[0].plot(100 * s["x"][:, 0], s["p"][:] / PA, lw=0.8, label=f"SPH, L/{n}")
        ax[0].plot(100 * g["x"][:, 0], g["p"][:] / PA, lw=0.8, ls="--", label=f"grid, {n} cells")
        _, _, xs, dp, dv = table[(n, t)]
        ax[1].plot(100 * xs, dp / PA, lw=0.6, label=f"L/{n}")
        ax[2].plot(100 * xs, dv, lw=0.6, label=f"L/{n}")
    for a in ax[1:]:
        a.axvspan(100 * (LENGTH - EXCLUDED), 100 * LENGTH + 0.1, color="0.9", label="left out")
    ax[0].set_ylabel("p (atm)")
    ax[1].set_ylabel("p SPH - p grid (atm)")
    ax[2].set_ylabel("v SPH - v grid (m/s)")
    ax[2].set_xlabel("x (cm)")
    ax[0].set_title(f"seed scene at {t:g} us: SPH and the Lagrangian grid")
    for a in ax:
        a.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out / "compare_grid_sph.png", dpi=90)
    print(f"figure: {out / 'compare_grid_sph.png'}")


if __name__ == "__main__":
    main()
