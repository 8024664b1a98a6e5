#!/usr/bin/env python3
"""The instructions a profiled kernel executed, by opcode, from scripts/gpu_profile.sh's
sass.csv in OUT_DIR: per warp and step, counted as scripts/ncu_stalls.py counts them (the
launch's executed instructions over its 32 particle warps and STEPS steps), with the
program-counter samples of each (docs/gpu-tuning-log.md, "The out-of-line phases"). Local memory
(LDL, STL) and calls (CALL, RET) tell a spilled or out-of-line build. Debian's python3 alone.

    scripts/ncu_opcodes.py OUT_DIR STEPS [OPCODE ...]
"""
import collections
import csv
import re
import sys

DEFAULT = ["LDL", "STL", "LDG", "STG", "LD", "ST", "LDC", "DFMA", "DMUL", "DADD", "MUFU", "IMAD",
           "BRA", "BSSY", "BSYNC", "CALL", "RET"]


def main():
    if len(sys.argv) < 3:
        sys.exit(__doc__)
    out, steps = sys.argv[1], int(sys.argv[2])
    wanted = sys.argv[3:] or DEFAULT
    rows = list(csv.reader(open(f"{out}/sass.csv")))
    header = rows[1]
    col = {h: i for i, h in enumerate(header)}
    executed = collections.Counter()
    samples = collections.Counter()
    total = 0.0
    for row in rows[2:]:
        if len(row) < len(header):
            continue
        try:
            exe = float(row[col["Instructions Executed"]] or 0)
            smp = float(row[col["Warp Stall Sampling (All Samples)"]] or 0)
        except ValueError:
            continue
        match = re.match(r"\s*(@!?U?P\w+\s+)?([A-Z0-9_]+)", row[col["Source"]])
        opcode = match.group(2) if match else "?"
        executed[opcode] += exe
        samples[opcode] += smp
        total += exe
    per = 32 * steps
    print(f"instructions a warp runs a step: {total / per:.0f}")
    print("opcode   a warp a step   samples")
    for op in wanted:
        print(f"  {op:6} {executed[op] / per:12.1f} {samples[op]:9.0f}")


if __name__ == "__main__":
    main()
