#!/usr/bin/env bash
# Builds the libFuzzer harnesses of tests/fuzz (clang, ASan + UBSan, -DRETARGET_FUZZ=ON, in
# build-fuzz/ or $BUILD_DIR) and runs each for a given time, starting from the committed
# corpus (tests/fuzz/corpus/<harness>, not modified: new inputs go to a working copy).
#
#   bash scripts/fuzz.sh [SECONDS_PER_HARNESS] [HARNESS...]     default 60 s, every harness
#   FUZZ_RUNS=2000 bash scripts/fuzz.sh                        a fixed number of inputs per
#                                                               harness from a fixed seed
#                                                               (FUZZ_SEED, default 1): the same
#                                                               inputs every run (what CI does)
#
# Prints, per harness, the executions, coverage (libFuzzer's cov: edges, ft: features) and
# the crashes; exit status 1 when any harness crashed. A crash input is left in
# $OUT_DIR/<harness>/crash-* (default build-fuzz/out): reproduce it with
#   build-fuzz/tests/fuzz/retarget_fuzz_<harness> <file>
# and, once fixed, commit it to tests/fuzz/corpus/<harness>/ (ctest fuzz.replay.<harness>
# then replays it in every build).
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
seconds=${1:-60}
shift || true
all=(settings_yaml fleet_yaml request schedule command telemetry status)
harnesses=("$@")
[ ${#harnesses[@]} -eq 0 ] && harnesses=("${all[@]}")
build_dir=${BUILD_DIR:-$here/build-fuzz}
out_dir=${OUT_DIR:-$build_dir/out}
jobs=${JOBS:-$(nproc)}

bash "$here/scripts/install-deps.sh"
if [ ! -f "$build_dir/CMakeCache.txt" ]; then
  cmake -S "$here" -B "$build_dir" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_C_COMPILER=clang \
    -DCMAKE_CXX_COMPILER=clang++ -DRETARGET_FUZZ=ON -DRETARGET_BENCHMARKS=OFF -DBUILD_TESTING=OFF \
    "-DCMAKE_CXX_FLAGS_RELWITHDEBINFO=-O1 -g1 -DNDEBUG" "-DCMAKE_C_FLAGS_RELWITHDEBINFO=-O1 -g1 -DNDEBUG" \
    >"$build_dir.configure.log" 2>&1 || { cat "$build_dir.configure.log" >&2; exit 1; }
fi
targets=()
for h in "${harnesses[@]}"; do targets+=("retarget_fuzz_$h"); done
cmake --build "$build_dir" -j"$jobs" --target "${targets[@]}"

export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
status=0
summary=()
for h in "${harnesses[@]}"; do
  work="$out_dir/$h"
  mkdir -p "$work/corpus"
  rm -f "$work"/crash-* "$work"/leak-* "$work"/timeout-* "$work"/oom-*  # those of an earlier run
  cp -n "$here/tests/fuzz/corpus/$h/"* "$work/corpus/" 2>/dev/null || true
  log="$work/fuzz.log"
  if [ -n "${FUZZ_RUNS:-}" ]; then
    budget=(-runs="$FUZZ_RUNS" -seed="${FUZZ_SEED:-1}")
    what="$FUZZ_RUNS inputs from seed ${FUZZ_SEED:-1}"
  else
    budget=(-max_total_time="$seconds")
    what="${seconds} s"
  fi
  echo "== fuzz $h for $what =="
  rc=0
  start=$(date +%s)
  "$build_dir/tests/fuzz/retarget_fuzz_$h" "${budget[@]}" -timeout=10 -rss_limit_mb=4096 \
    -max_len=8192 -print_final_stats=1 -artifact_prefix="$work/" "$work/corpus" >"$log" 2>&1 || rc=$?
  execs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$log" | grep -o '[0-9]*$' || true)
  cov=$(grep -Eo 'cov: [0-9]+ ft: [0-9]+' "$log" | tail -1 || true)
  crashes=$(ls "$work" | grep -cE '^(crash|leak|timeout|oom)-' || true)
  line="$h: ${execs:-?} executions in $(( $(date +%s) - start )) s, ${cov:-no coverage line}, corpus $(ls "$work/corpus" | wc -l) inputs, $crashes crash/leak/timeout inputs"
  summary+=("$line")
  if [ "$rc" -ne 0 ] || [ "$crashes" -ne 0 ]; then
    status=1
    echo "$line" >&2
    grep -E 'ERROR|FUZZ FINDING|terminate|SUMMARY|==[0-9]+==' "$log" | head -20 >&2 || true
  fi
done
echo "== fuzz summary =="
printf '%s\n' "${summary[@]}"
exit "$status"
