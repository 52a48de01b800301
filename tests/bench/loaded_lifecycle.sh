#!/bin/bash
# The lifecycle invariants on a loaded machine: e2e.lifecycle (a request storm with several
# planner workers, each process SIGKILLed and restarted mid-manoeuvre), e2e.failover and
# e2e.faults, ROUNDS times, beside two CPU-bound processes (one per core of a 2-core machine).
# Prints each test's result per round and the load average at the end. The burners are ended by
# their pids, whatever happens.
#
#   tests/bench/loaded_lifecycle.sh [BUILD_DIR] [ROUNDS]
set -u
build=${1:-build}
rounds=${2:-2}
[ -f "$build/CTestTestfile.cmake" ] || { echo "loaded_lifecycle: no build tree at $build" >&2; exit 2; }
timeout 1800 sh -c 'while :; do :; done' & burner1=$!
timeout 1800 sh -c 'while :; do :; done' & burner2=$!
trap 'kill "$burner1" "$burner2" 2>/dev/null' EXIT
failed=0
for round in $(seq 1 "$rounds"); do
  echo "== round $round of $rounds, two CPU burners running"
  (cd "$build" && ctest -R "^(e2e.lifecycle|e2e.failover|e2e.faults)$" --output-on-failure) > /tmp/loaded_lifecycle.$$.log 2>&1
  rc=$?
  grep -E "Test +#|tests passed|FAILED|Failure" /tmp/loaded_lifecycle.$$.log
  [ "$rc" -eq 0 ] || { failed=1; echo "   (round $round failed: full output in /tmp/loaded_lifecycle.$$.log)"; }
done
uptime
exit $failed
