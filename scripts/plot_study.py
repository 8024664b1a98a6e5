#!/usr/bin/python3
"""The Pareto plot of a study (docs/study.md): error against wall time, log-log, one panel per
error column, one marker per integrator, the Pareto front of the points that ran, failed points
as crosses along the top edge and the reference (error 0) along the bottom edge.

Usage: plot_study.py OUT/study.csv [-o OUT/study.png] [--error COLUMN]...
By default the panels are the L1 error of each field at the last compare time."""
import argparse
import csv
import os
import re

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
from matplotlib.transforms import blended_transform_factory

MARKERS = ["o", "s", "^", "D", "v", "P", "*", "X", "<", ">"]


def default_errors(header):
    """For each field, the L1 column of its last compare time."""
    last = {}
    for name in header:
        m = re.fullmatch(r"L1_(.+)@(.+)", name)
        if m:
            field, t = m.group(1), float(m.group(2))
            if field not in last or t > last[field][0]:
                last[field] = (t, name)
    return [name for _, name in last.values()]


def number(text):
    try:
        return float(text)
    except ValueError:
        return None


def pareto_front(points):
    """The points no other is both faster and more accurate than, by wall time."""
    front, best = [], float("inf")
    for wall, err in sorted(points):
        if err < best:
            front.append((wall, err))
            best = err
    return front


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("csv")
    parser.add_argument("-o", "--output", help="PNG (default: study.png beside the CSV)")
    parser.add_argument("--error", action="append", help="error column (repeatable)")
    args = parser.parse_args()
    with open(args.csv, newline="") as f:
        reader = csv.DictReader(f)
        header = reader.fieldnames or []
        rows = list(reader)
    errors = args.error or default_errors(header)
    if not errors:
        raise SystemExit(f"{args.csv}: no error columns (the study compares nothing)")
    for e in errors:
        if e not in header:
            raise SystemExit(f"{args.csv}: no column {e}")
    group_key = "integrator.integrator" if "integrator.integrator" in header else None
    groups = sorted({r[group_key] if group_key else "all points" for r in rows})
    marker = {g: MARKERS[k % len(MARKERS)] for k, g in enumerate(groups)}

    fig, axes = plt.subplots(1, len(errors), figsize=(4.8 * len(errors), 4.2), squeeze=False)
    for ax, column in zip(axes[0], errors):
        edge = blended_transform_factory(ax.transData, ax.transAxes)
        ran, walls = [], []
        for g in groups:
            xs, ys, ids = [], [], []
            for r in rows:
                if (r[group_key] if group_key else "all points") != g:
                    continue
                wall, err = number(r["wall_seconds"]), number(r[column])
                if wall is None or wall <= 0:
                    continue
                walls.append(wall)
                if r["status"] != "ok" or err is None:
                    ax.plot([wall], [0.96], "x", color="tab:red", ms=8, transform=edge)
                    ax.annotate(r["point"], (wall, 0.96), xycoords=edge, fontsize=6,
                                xytext=(3, -8), textcoords="offset points", color="tab:red")
                elif err == 0:
                    ax.plot([wall], [0.04], marker[g], mfc="none", color="k", ms=8,
                            transform=edge)
                    ax.annotate(r["point"] + " (reference)", (wall, 0.04), xycoords=edge,
                                fontsize=6, xytext=(4, 3), textcoords="offset points")
                else:
                    xs.append(wall), ys.append(err), ids.append(r["point"])
            ran += list(zip(xs, ys))
            ax.plot(xs, ys, marker[g], ls="none", ms=6, label=g)
            for x, y, i in zip(xs, ys, ids):
                ax.annotate(i, (x, y), fontsize=6, xytext=(3, 3), textcoords="offset points")
        front = pareto_front(ran)
        if front:
            ax.step(*zip(*front), where="post", color="0.5", lw=0.8, zorder=0,
                    label="Pareto front")
        ax.set_xscale("log")
        if ran:
            ax.set_yscale("log")
            lo, hi = min(y for _, y in ran), max(y for _, y in ran)
            ax.set_ylim(lo / 3, hi * 3)  # room for the failed and reference edges
        if walls:
            ax.set_xlim(min(walls) / 1.5, max(walls) * 1.5)
        ax.set_xlabel("wall time of the run (s)")
        ax.set_ylabel(f"{column} (relative)")
        ax.set_title(column, fontsize=10)
        ax.grid(True, which="both", alpha=0.3)
        if any(r["status"] != "ok" for r in rows):
            ax.text(0.99, 0.90, "x: failed", color="tab:red", fontsize=7, ha="right",
                    transform=ax.transAxes)
    axes[0][0].legend(fontsize=7, loc="lower left", bbox_to_anchor=(0.0, 0.08))
    name = os.path.basename(os.path.dirname(os.path.abspath(args.csv)))
    fig.suptitle(f"study {name}: error against cost", fontsize=11)
    fig.tight_layout()
    out = args.output or os.path.join(os.path.dirname(args.csv), "study.png")
    fig.savefig(out, dpi=120)


if __name__ == "__main__":
    main()
