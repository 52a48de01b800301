#!/usr/bin/env bash
# Runs every test: installs what is missing (as root), builds, runs the unit and the
# multi-process integration tests, then rebuilds the unit tests with AddressSanitizer and
# UndefinedBehaviorSanitizer and runs them again. Exit status 0 only when all pass.
#
#   bash scripts/test.sh            everything
#   SKIP_SANITIZERS=1 bash scripts/test.sh   without the sanitizer pass
#   SKIP_FUZZ=1 bash scripts/test.sh         without the short fuzzing run (FUZZ_SECONDS per
#                                            harness, default 5; scripts/fuzz.sh, clang)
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
  BUILD_DIR="$here/build-asan" bash "$here/scripts/build.sh" \
    -DRETARGET_SANITIZE=ON -DRETARGET_UNIT_ONLY=ON -DRETARGET_BENCHMARKS=OFF
  ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
    ctest --test-dir "$here/build-asan" --output-on-failure -j"$jobs" -L unit --timeout 900
fi
if [ "${SKIP_FUZZ:-0}" != 1 ]; then
  echo "== fuzzing: every harness of tests/fuzz for ${FUZZ_SECONDS:-5} s (libFuzzer, ASan + UBSan) =="
  JOBS="$jobs" bash "$here/scripts/fuzz.sh" "${FUZZ_SECONDS:-5}"
fi
echo "== all tests passed =="
