#!/usr/bin/env bash
# Builds timed side by side on 2 cores, the CPU side of the seed's GPU-against-2-cores ratio:
#   scripts/cpu_ab.sh OUT_DIR ROUNDS BUBBLY [BUBBLY ...]
# Each round runs every binary once on the seed scene's first 0.2 ms, pinned to cores 0 and 1
# (`taskset -c 0,1 ... --set threads=2`), the order rotated by one each round (the first
# round A B C, the next B C A, ...), so that neither the machine's drift nor a binary's place
# after another falls on one build alone: the 2-core runs of one host spread by up to 20%
# (docs/gpu-tuning-log.md, "The host's right-hand side"). Writes the runs' summaries as
# OUT_DIR/K_ROUND.json (K the binary's place in the list), prints each run's wall time as it
# ends, then per binary the wall times, their median, the steps and energy_gain (the builds
# should agree on both where their CPU arithmetic is the same), and whether the output files of
# the first round are the first binary's byte for byte (summary.json aside). Prints, and writes
# as OUT_DIR/topology.txt, the threads that share a core with cpu0 and with cpu1 ("0" and "1":
# two cores). Debian's python3 alone.
set -uo pipefail
[ $# -ge 3 ] || { sed -n 2,3p "$0" >&2; exit 2; }
out=$1
rounds=$2
shift 2
scene="$(dirname "$0")/../cases/decompression_1d.toml"
mkdir -p "$out"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
binaries=("$@")
count=${#binaries[@]}
# Whether cores 0 and 1 are two cores or two threads of one decides what "2 cores" measures.
for c in 0 1; do
  echo "cpu$c: threads of its core $(cat /sys/devices/system/cpu/cpu$c/topology/thread_siblings_list 2> /dev/null || echo unknown)"
done | tee "$out/topology.txt"
for ((r = 1; r <= rounds; ++r)); do
  for ((j = 0; j < count; ++j)); do
    k=$(((j + r - 1) % count))
    name="${k}_$r"
    if timeout 600 taskset -c 0,1 "${binaries[$k]}" run "$scene" --set t_end=2e-4 \
      --set 'times=[2e-4]' --set threads=2 --quiet -o "$work/$name" > /dev/null 2>&1; then
      cp "$work/$name/summary.json" "$out/$name.json"
      python3 -c 'import json, sys; s = json.load(open(sys.argv[1]))
print(sys.argv[2], s["steps"], "steps", s["wall_seconds"], "s")' "$out/$name.json" \
        "$name (${binaries[$k]}):"
    else
      echo "$name (${binaries[$k]}): failed"
    fi
    # The first round's outputs are kept for the comparison below.
    [ "$r" -eq 1 ] || rm -rf "${work:?}/$name"
  done
done
for ((k = 1; k < count; ++k)); do
  differs=0
  if [ -d "$work/0_1" ] && [ -d "$work/${k}_1" ]; then
    while IFS= read -r f; do
      cmp -s "$work/0_1/$f" "$work/${k}_1/$f" || { echo "$k: $f differs from 0's"; differs=1; }
    done < <(cd "$work/0_1" && find . -type f ! -name summary.json)
    [ "$differs" -eq 1 ] || echo "$k: the output files are 0's byte for byte"
  fi
done
python3 - "$out" "$rounds" "$@" << 'PY'
import json, os, statistics, sys
out, rounds, binaries = sys.argv[1], int(sys.argv[2]), sys.argv[3:]
for k, path in enumerate(binaries):
    runs = []
    for r in range(1, rounds + 1):
        try:
            with open(os.path.join(out, f"{k}_{r}.json")) as f:
                runs.append(json.load(f))
        except (OSError, ValueError):
            pass
    if not runs:
        print(f"{k} {path}: no run finished")
        continue
    walls = [s["wall_seconds"] for s in runs]
    print(f"{k} {path}: wall " + ", ".join(f"{w:.2f}" for w in walls)
          + f" s; median {statistics.median(walls):.2f} s; {runs[0]['steps']} steps, "
          + f"energy_gain {runs[0]['energy_gain']!r}")
PY
