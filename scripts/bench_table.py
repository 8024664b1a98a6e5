#!/usr/bin/env python3
"""Turns the JSON of `bubbly bench ... --benchmark_format=json` into a Markdown table of
medians (run it with --benchmark_repetitions=N). Usage: bench_table.py RESULT.json"""
import json
import sys


def main(path):
    with open(path) as f:
        data = json.load(f)
    ctx = data["context"]
    print(f"host: {ctx.get('host_name', '?')}, {ctx.get('num_cpus', '?')} CPUs at "
          f"{ctx.get('mhz_per_cpu', '?')} MHz, date {ctx.get('date', '?')}")
    rows = [b for b in data["benchmarks"] if b.get("aggregate_name", "median") == "median"]
    if not rows:
        return
    counters = [k for k in rows[0] if k.endswith("_per_s") or k in ("per_thread", "steps",
                                                                      "rhs", "error")]
    print("\n| benchmark | time (ms) | " + " | ".join(counters) + " |")
    print("| --- | --- | " + " | ".join("---" for _ in counters) + " |")
    for b in rows:
        name = b.get("run_name", b["name"]).replace("/real_time", "")
        unit = {"ns": 1e-6, "us": 1e-3, "ms": 1.0, "s": 1e3}[b["time_unit"]]
        vals = []
        for k in counters:
            v = b.get(k, float("nan"))
            vals.append(f"{v:.3g}" if abs(v) < 1e4 else f"{v:.3e}")
        print(f"| {name} | {b['real_time'] * unit:.3f} | " + " | ".join(vals) + " |")


if __name__ == "__main__":
    main(sys.argv[1])
