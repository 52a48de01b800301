#!/usr/bin/env bash
# Runs every test: installs what is missing (as root), builds, runs the unit and the
# multi-process integration tests, then rebuilds the unit tests with AddressSanitizer and
# UndefinedBehaviorSanitizer and runs them again. Exit status 0 only when all pass.
#
#   bash scripts/test.sh            everything
#   SKIP_SANITIZERS=1 bash scripts/test.sh   without the sanitizer pass
#   SKIP_FUZZ=1 bash scripts/test.sh         without the short fuzzing run (scripts/fuzz.sh,
#                                            clang): FUZZ_RUNS inputs per harness (default
#                                            10000) from the fixed seed FUZZ_SEED (default 1),
#                                            so every run tries the same inputs and a landing
#                                            is never refused by a finding that was always
#                                            there; exploratory fuzzing (new seeds, minutes per
#                                            harness) is `bash scripts/fuzz.sh 300`.
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
jobs=${JOBS:-$(nproc)}

echo "== build (RelWithDebInfo) =="
BUILD_DIR="$here/build" bash "$here/scripts/build.sh"

echo "== unit and integration tests =="
# Integration tests each use their own DDS domain, so they may run in parallel.
ctest --test-dir "$here/build" --output-on-failure -j"$jobs" --timeout 600

if [ "${SKIP_SANITIZERS:-0}" != 1 ]; then
  echo "== unit tests under AddressSanitizer + UndefinedBehaviorSanitizer =="
  # -O1 -g1: line tables are all a sanitizer report needs, and at -O2 -g GCC's variable
  # tracking under ASan compiles the planner's largest file in 129 s instead of 38 s.
  BUILD_DIR="$here/build-asan" bash "$here/scripts/build.sh" \
    -DRETARGET_SANITIZE=ON -DRETARGET_UNIT_ONLY=ON -DRETARGET_BENCHMARKS=OFF \
    "-DCMAKE_CXX_FLAGS_RELWITHDEBINFO=-O1 -g1 -DNDEBUG" "-DCMAKE_C_FLAGS_RELWITHDEBINFO=-O1 -g1 -DNDEBUG"
  ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
    ctest --test-dir "$here/build-asan" --output-on-failure -j"$jobs" -L unit --timeout 900
fi
if [ "${SKIP_FUZZ:-0}" != 1 ]; then
  echo "== fuzzing: every harness of tests/fuzz, ${FUZZ_RUNS:-10000} inputs from seed ${FUZZ_SEED:-1} (libFuzzer, ASan + UBSan) =="
  FUZZ_RUNS="${FUZZ_RUNS:-10000}" FUZZ_SEED="${FUZZ_SEED:-1}" JOBS="$jobs" bash "$here/scripts/fuzz.sh"
fi
echo "== all tests passed =="
