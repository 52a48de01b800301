#!/bin/bash
# Whole-process wall time of the CLI (issue 8): `retarget --help` and `retarget plan` (no DDS:
# retarget links no Fast DDS), beside `retarget-dds --help` (the DDS commands' program, which
# loads Fast DDS as every `retarget` did before). Median, p90 and max of N runs each, in one run.
#   tests/bench/cli_startup_bench.sh [BUILD_DIR] [N]     (default build, 50)
set -eu
build=${1:-build}
n=${2:-50}
retarget=$build/tools/retarget
dds=$build/tools/retarget-dds
[ -x "$retarget" ] && [ -x "$dds" ] || { echo "build $retarget and $dds first" >&2; exit 2; }

measure() {  # label, command...
  local label=$1
  shift
  local times=()
  for ((i = 0; i < n; ++i)); do
    local start end
    start=$(date +%s%N)
    "$@" > /dev/null 2>&1
    end=$(date +%s%N)
    times+=($(( (end - start) / 1000 )))
  done
  local sorted
  sorted=$(printf '%s\n' "${times[@]}" | sort -n)
  local median p90 max
  median=$(echo "$sorted" | sed -n "$(( (n + 1) / 2 ))p")
  p90=$(echo "$sorted" | sed -n "$(( (n * 9 + 9) / 10 ))p")
  max=$(echo "$sorted" | tail -1)
  awk -v l="$label" -v a="$median" -v b="$p90" -v c="$max" \
    'BEGIN { printf "  %-44s median %7.2f ms   p90 %7.2f ms   max %7.2f ms\n", l, a / 1000, b / 1000, c / 1000 }'
}

echo "cli_startup_bench: $n runs each, $(nproc) cores; each run timed by two date(1) calls, whose"
echo "cost (and the shell's fork and exec) is the /bin/true row: subtract it"
measure "/bin/true (the measurement's own cost)" /bin/true
measure "retarget --help (no DDS)" "$retarget" --help
measure "retarget-dds --help (Fast DDS loaded)" "$dds" --help
measure "retarget plan --model C --psi-deg 30" "$retarget" plan --model C --psi-deg 30
measure "retarget plan --model C --psi-deg 150" "$retarget" plan --model C --psi-deg 150
