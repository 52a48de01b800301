#!/usr/bin/env bash
# Installs what is missing (as root) and builds the project into build/ (or $BUILD_DIR).
# Extra arguments go to the CMake configure step.
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
build_dir=${BUILD_DIR:-$here/build}
jobs=${JOBS:-$(nproc)}

bash "$here/scripts/install-deps.sh"
# -g1 (line tables: backtraces and sanitizer reports keep file:line) instead of -g: GCC's
# variable tracking made the full -g build about a third slower (the planner's largest file:
# 20 s at -O2 -g, 12.6 s at -O2 -g1). Arguments after these override them.
cmake -S "$here" -B "$build_dir" -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  "-DCMAKE_CXX_FLAGS_RELWITHDEBINFO=-O2 -g1 -DNDEBUG" "-DCMAKE_C_FLAGS_RELWITHDEBINFO=-O2 -g1 -DNDEBUG" \
  "$@" >"$build_dir.configure.log" 2>&1 || {
  cat "$build_dir.configure.log" >&2
  exit 1
}
cmake --build "$build_dir" -j"$jobs"
