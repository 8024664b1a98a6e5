#!/usr/bin/env python3
"""The instructions a profiled kernel executed, by opcode, from scripts/gpu_profile.sh's
sass.csv in OUT_DIR: per warp and step, counted as scripts/ncu_stalls.py counts them (the
launch's executed instructions over its warps and STEPS steps), with the program-counter
samples of each (docs/gpu-tuning-log.md, "The out-of-line phases"). Local memory (LDL, STL)
and calls (CALL, RET) tell a spilled or out-of-line build. Debian's python3 alone.

    scripts/ncu_opcodes.py OUT_DIR STEPS [OPCODE ...]
"""
import collections
import os
import re
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from ncu_stalls import sass_rows, warps_of  # noqa: E402  (the same reading of sass.csv)

DEFAULT = ["LDL", "STL", "LDG", "STG", "LD", "ST", "LDC", "DFMA", "DMUL", "DADD", "MUFU", "IMAD",
           "BRA", "BSSY", "BSYNC", "CALL", "RET"]


def main():
    if len(sys.argv) < 3:
        sys.exit(__doc__)
    out, steps = sys.argv[1], int(sys.argv[2])
    wanted = sys.argv[3:] or DEFAULT
    rows, executed, samples = sass_rows(f"{out}/sass.csv")
    by_opcode = collections.Counter()
    samples_by_opcode = collections.Counter()
    for row, exe, smp in zip(rows, executed, samples):
        match = re.match(r"\s*(@!?U?P\w+\s+)?([A-Z0-9_]+)", row["Source"] or "")
        opcode = match.group(2) if match else "?"
        by_opcode[opcode] += exe
        samples_by_opcode[opcode] += smp
    per = warps_of(executed, steps) * steps
    print(f"instructions a warp runs a step: {sum(executed) / per:.0f}")
    print("opcode   a warp a step   samples")
    for op in wanted:
        print(f"  {op:6} {by_opcode[op] / per:12.1f} {samples_by_opcode[op]:9.0f}")


if __name__ == "__main__":
    main()
