#!/usr/bin/env python3
"""The FP64 roof of a profiled layer kernel, from scripts/gpu_profile.sh's exports (raw.csv and,
for the large layer, summary.json in OUT_DIR): the FP64 instructions each particle-step
executes (adds, multiplies, fused multiply-adds, one thread each, as the SASS counters count
them), the cycles the SMs' FP64 pipes were busy, and the particle-steps per second the kernel
could reach were those pipes busy on every SM all the time, beside the memory floor of
bench/layer.hpp (208 bytes per particle-step) at a given copy bandwidth. docs/performance.md.
Debian's python3 alone.

    scripts/ncu_fp64.py OUT_DIR [PARTICLE_STEPS [COPY_BANDWIDTH_B_PER_S]]

PARTICLE_STEPS: the profiled launch's steps times its particles (- or left out: summary.json's,
for a run of one launch); COPY_BANDWIDTH: bench layer's layer_copy_bandwidth (default 3.00e12, the
H100's of docs/performance.md).
"""
import csv
import json
import os
import sys

STATE_BYTES = 208.0  # bench/layer.hpp: layer_state_bytes()


def number(text):
    try:
        return float(text.replace(",", ""))
    except (AttributeError, ValueError):
        return 0.0


def main():
    out = sys.argv[1]
    rows = list(csv.reader(open(os.path.join(out, "raw.csv"))))
    if len(rows) != 3:
        sys.exit(f"{out}/raw.csv: expected one profiled kernel, found {len(rows) - 2}")
    m = {h: number(v) for h, v in zip(rows[0], rows[2])}
    if len(sys.argv) > 2 and sys.argv[2] != "-":
        particle_steps = float(sys.argv[2])
    else:
        s = json.load(open(os.path.join(out, "summary.json")))
        particle_steps = float(s["steps"]) * float(s["particles"])
    bandwidth = float(sys.argv[3]) if len(sys.argv) > 3 else 3.00e12
    seconds = m["gpu__time_duration.sum"] * 1e-3  # exported in ms
    cycles = seconds * m["smsp__cycles_elapsed.avg.per_second"] * 1e9  # exported in GHz
    per_step = {}
    for op in ("dadd", "dmul", "dfma"):
        rate = m[f"smsp__sass_thread_inst_executed_op_{op}_pred_on.sum.per_cycle_elapsed"]
        per_step[op] = rate * cycles / particle_steps
    fp64 = sum(per_step.values())
    # Busy share of the FP64 pipes over the kernel, every SM: the time the kernel would take
    # with those pipes busy all the time is that share of its time.
    busy = m["sm__pipe_fp64_cycles_active.sum.pct_of_peak_sustained_elapsed"] / 100.0
    roof = particle_steps / (busy * seconds)
    floor = bandwidth / STATE_BYTES
    achieved = particle_steps / seconds
    print(f"kernel: {seconds * 1e3:.3f} ms for {particle_steps:.4g} particle-steps "
          f"({achieved:.3g} particle-steps/s, {100 * achieved / floor:.1f}% of the floor)")
    print("FP64 instructions per particle-step: "
          + ", ".join(f"{op} {n:.0f}" for op, n in per_step.items()) + f"; in all {fp64:.0f}")
    print(f"FP64 pipes busy {100 * busy:.2f}% of the kernel's time (every SM)")
    print(f"FP64 roof: {roof:.3g} particle-steps/s; memory floor at {bandwidth:.3g} B/s: "
          f"{floor:.3g}; the roof is {100 * roof / floor:.1f}% of the floor")
    # The adds, multiplies and FMAs alone at one per FP64 lane per cycle on every SM: the roof
    # were every other FP64-pipe instruction (compares, conversions) gone and no lane idle.
    lanes = m["sm__sass_thread_inst_executed_op_dfma_pred_on.sum.peak_sustained"]
    ideal = lanes * m["smsp__cycles_elapsed.avg.per_second"] * 1e9 / fp64
    print(f"the adds, multiplies and FMAs alone at {lanes:.0f} a cycle: {ideal:.3g} "
          f"particle-steps/s, {100 * ideal / floor:.1f}% of the floor")
    print(f"the kernel reaches {100 * achieved / roof:.1f}% of its FP64 roof")


main()
