#!/usr/bin/env python3
"""Where a profiled kernel's instructions and samples come from in the source: scripts/
gpu_profile.sh's per-instruction counters (sass.csv) joined with the kernel's disassembly with
line information (kernel_sass.txt, nvdisasm -gi, written by gpu_profile.sh where the toolkit has
nvdisasm), summed per source line: the line an instruction is on, and the line of
gpu/layer_phases.hpp it was inlined into (which phase). Debian's python3 alone.

    scripts/ncu_lines.py OUT_DIR [STEPS [ROWS]]       the tables (STEPS: steps in the launch)
    nvdisasm -gi -c K.cubin | scripts/ncu_lines.py --extract NAME_PART...
                                                      the functions whose (mangled) name holds
                                                      every NAME_PART, from a disassembly
"""
import os
import re
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from ncu_stalls import sass_rows, warps_of  # noqa: E402

FUNCTION = re.compile(r"^\s*\.text\.(\S+):\s*$|^\s*\.section\s+\.text\.([^,\s]+)")
LINE = re.compile(r'//## File "([^"]+)", line (\d+)(.*)$')
INSTRUCTION = re.compile(r"/\*([0-9a-f]{4,})\*/\s+(.*?)\s*;?\s*(?:/\*|$)")


def extract(parts):
    keep = False
    for text in sys.stdin:
        m = FUNCTION.match(text)
        if m:
            name = m.group(1) or m.group(2)
            keep = all(p in name for p in parts)
        if keep:
            sys.stdout.write(text)


def disassembly(path):
    """The instructions of the first function in the file, each with (file, line, chain)."""
    out, where, name, building = [], None, None, False
    for text in open(path):
        m = FUNCTION.match(text)
        if m:
            found = m.group(1) or m.group(2)
            if name is None:
                name = found
            elif found != name:
                break
            continue
        m = LINE.search(text)
        if m:
            # nvdisasm -gi writes an inlined instruction's chain one level a line, innermost
            # first, each line naming its caller: consecutive lines make one chain.
            if not building:
                where, building = [], True
            where.append((m.group(1), int(m.group(2))))
            continue
        m = INSTRUCTION.search(text)
        if m:
            building = False
            out.append((m.group(2), where or [("?", 0)]))
    return name, out


def opcode(text):
    words = [w for w in text.split() if not w.startswith("@")]
    return words[0].split(".")[0] if words else ""


def short(path):
    for root in ("/physics/", "/solvers/", "/gpu/", "/framework/"):
        k = path.find(root)
        if k >= 0:
            return path[k + 1:]
    return path.rsplit("/", 1)[-1]


def report(out_dir, steps, top):
    rows, executed, samples = sass_rows(f"{out_dir}/sass.csv")
    name, code = disassembly(f"{out_dir}/kernel_sass.txt")
    if len(code) != len(rows):
        sys.exit(f"ncu_lines: {len(rows)} instructions profiled, {len(code)} disassembled ({name})")
    mismatched = sum(1 for r, (text, _) in zip(rows, code) if opcode(r["Source"]) != opcode(text))
    if mismatched > len(rows) // 100:
        sys.exit(f"ncu_lines: {mismatched} opcodes differ between the profile and the disassembly")
    total_e, total_s = sum(executed), sum(samples)
    by_line, by_phase, by_step = {}, {}, {}
    for e, s, (_, chain) in zip(executed, samples, code):
        inner = f"{short(chain[0][0])}:{chain[0][1]}"
        lines = [f"{short(f)}:{n}" for f, n in chain if f.endswith("layer_phases.hpp")]
        phase = lines[0] if lines else "-"
        step = lines[-1] if lines else "-"
        for table, key in ((by_line, inner), (by_phase, phase), (by_step, step)):
            t = table.setdefault(key, [0.0, 0.0])
            t[0] += e
            t[1] += s
    warps = 1.0
    if steps:
        warps = warps_of(executed, steps)
        print(f"warps: {warps:.0f}; instructions a warp runs a step: {total_e / warps / steps:.0f}")
    for title, table in (("source line", by_line),
                         ("line of gpu/layer_phases.hpp it was inlined into", by_phase),
                         ("outermost line of gpu/layer_phases.hpp (the step's parts)", by_step)):
        print(f"\nby {title}: share of the samples, of the instructions executed"
              + (", instructions a warp runs a step" if steps else ""))
        for key, (e, s) in sorted(table.items(), key=lambda kv: -kv[1][1])[:top]:
            per = f"  {e / warps / steps:8.0f}" if steps else ""
            print(f"  {100 * s / total_s:5.1f}%  {100 * e / total_e:5.1f}%{per}  {key}")


if __name__ == "__main__":
    if len(sys.argv) > 1 and sys.argv[1] == "--extract":
        extract(sys.argv[2:])
    else:
        report(sys.argv[1], int(sys.argv[2]) if len(sys.argv) > 2 else 0,
               int(sys.argv[3]) if len(sys.argv) > 3 else 40)
