#!/usr/bin/env python3
"""How far each particle's pair-sweep candidates reach in the cell list's sorted order, for the
snapshots of a 1D SPH run: the CPU's cell list (cells one kernel support wide from the lowest
particle, sorted by (cell, index)) built from each snapshot's x, and for every particle the
sorted positions of the cells around its own, counted below and above its own position: the
steps the GPU sweep's walk takes each way. It was written for a window of 5 positions a side
loaded at once (5207bb5), which was slower and was reverted (docs/gpu-tuning-log.md, "The
candidates' window"). Debian's python3 and python3-h5py.

    scripts/candidate_reach.py RUN/snapshots.h5 SUPPORT [REACH]

SUPPORT: the kernel's support in metres (the seed: 2 h = 2 x 1.3 x 5e-5 = 1.3e-4).
"""
import sys

import h5py
import numpy as np


def reach(x, support):
    """(below, above) for every particle of positions x, in sorted order."""
    cell = np.floor((x - x.min()) / support).astype(int)
    order = np.lexsort((np.arange(len(x)), cell))
    cells = cell[order]
    # The first sorted position of a cell >= c - 1 and the last of a cell <= c + 1.
    first = np.searchsorted(cells, cells - 1, side="left")
    last = np.searchsorted(cells, cells + 1, side="right") - 1
    s = np.arange(len(x))
    return s - first, last - s


def main():
    if len(sys.argv) < 3:
        sys.exit(__doc__)
    support = float(sys.argv[2])
    window = int(sys.argv[3]) if len(sys.argv) > 3 else 5
    with h5py.File(sys.argv[1], "r") as f:
        for name in sorted(f["snapshots"]):
            snap = f["snapshots"][name]
            x = np.asarray(snap["x"]).reshape(-1)
            below, above = reach(x, support)
            past = int(((below > window) | (above > window)).sum())
            t = snap.attrs.get("time", float("nan"))
            print(f"snapshot {name} (t = {t:g} s): {len(x)} particles, candidates "
                  f"{(below + above + 1).mean():.2f} on average, reach below {below.max()}, "
                  f"above {above.max()}; past a window of {window}: {past}")


if __name__ == "__main__":
    main()
