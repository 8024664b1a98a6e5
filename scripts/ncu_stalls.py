#!/usr/bin/env python3
"""What a profiled kernel's warps wait for, from scripts/gpu_profile.sh's exports (raw.csv and
sass.csv in OUT_DIR): the shares of the stall reasons (program-counter samples), the
instructions a warp runs, the kernel's size, and the code regions with the most samples
(executed runs of instructions) with what their samples wait for (docs/gpu-tuning-log.md).
Debian's python3 alone.

    scripts/ncu_stalls.py OUT_DIR [STEPS]      STEPS: steps in the launch (to give per step)
"""
import csv
import sys

REASONS = ["no_inst", "wait", "long_sb", "barrier", "selected", "branch_resolving", "membar",
           "short_sb"]


def number(text):
    try:
        return float(text.replace(",", ""))
    except (AttributeError, ValueError):
        return 0.0


def stall_shares(raw_path):
    rows = list(csv.reader(open(raw_path)))
    header, values = rows[0], rows[2]
    samples = {h[len("smsp__pcsamp_warps_issue_stalled_"):]: number(v)
               for h, v in zip(header, values)
               if h.startswith("smsp__pcsamp_warps_issue_stalled_") and not h.endswith("_not_issued")}
    total = sum(samples.values())
    print("stall reason (share of the program-counter samples):")
    for name, n in sorted(samples.items(), key=lambda kv: -kv[1]):
        if n > 0:
            print(f"  {name:24} {100 * n / total:5.1f}%")


def sass_rows(sass_path):
    """The per-instruction rows of sass.csv, with their executed counts and samples."""
    with open(sass_path) as f:
        next(f)  # the kernel's name
        rows = list(csv.DictReader(f))
    executed = [number(r["Instructions Executed"]) for r in rows]
    samples = [number(r["Warp Stall Sampling (All Samples)"]) for r in rows]
    return rows, executed, samples


def warps_of(executed, steps):
    """The warps of the launch: the commonest count is the straight path, run once a step by
    every warp."""
    counts = {}
    for e in executed:
        if e > 0:
            counts[e] = counts.get(e, 0) + 1
    return max(counts, key=counts.get) / steps


def regions(sass_path, steps):
    rows, executed, samples = sass_rows(sass_path)
    print(f"instructions in the kernel: {len(rows)}; executed at least once: "
          f"{sum(1 for e in executed if e > 0)}")
    if steps:
        warps = warps_of(executed, steps)
        print(f"warps: {warps:.0f}; instructions a warp runs a step: "
              f"{sum(executed) / warps / steps:.0f}")
    runs, run = [], None
    for k, e in enumerate(executed):
        if e <= 0:
            continue
        if run is None or k - run[1] > 8:  # a gap of unexecuted code ends a run
            run = [k, k]
            runs.append(run)
        run[1] = k
    total = sum(samples)
    # The bubble right-hand side's inlined copies: runs with 35 or more uniform moves (its
    # folded constants), a signature of that code in nvcc's output for sm_90.
    copies = [r for r in runs
              if sum(1 for k in range(r[0], r[1] + 1) if rows[k]["Source"].split()[:1] == ["UMOV"]) >= 35]
    in_copies = sum(sum(samples[a:b + 1]) for a, b in copies)
    fetch = sum(number(rows[k].get("stall_no_inst", "0")) for a, b in copies for k in range(a, b + 1))
    if in_copies:
        print(f"right-hand-side copies: {len(copies)}, {100 * in_copies / total:.1f}% of the samples, "
              f"{100 * fetch / in_copies:.0f}% of theirs waiting for instructions")
    print("regions with the most samples (instruction range: share; share of it per reason):")
    ranked = sorted(runs, key=lambda r: -sum(samples[r[0]:r[1] + 1]))
    for a, b in ranked[:12]:
        part = sum(samples[a:b + 1])
        why = {x: sum(number(rows[k].get("stall_" + x, "0")) for k in range(a, b + 1))
               for x in REASONS}
        detail = " ".join(f"{x} {100 * v / part:.0f}%" for x, v in why.items() if v > 0.05 * part)
        print(f"  [{a:6}, {b:6}] {100 * part / total:5.1f}%  {detail}")


if __name__ == "__main__":
    out = sys.argv[1]
    stall_shares(f"{out}/raw.csv")
    regions(f"{out}/sass.csv", int(sys.argv[2]) if len(sys.argv) > 2 else 0)
