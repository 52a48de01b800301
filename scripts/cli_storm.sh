#!/usr/bin/env bash
# Many `retarget request` CLIs at once against a running system (issue 9: a Fast DDS assertion,
# PDP.cpp:1140 `GUID_t::unknown() != remote_participant->m_guid`, was once seen on a CLI's exit
# when 100 ran at once; README "Many CLIs at once" explains it).
#
#   bash scripts/cli_storm.sh [CLIS] [ROUNDS] [DOMAIN_ID]       default 100 CLIs, 3 rounds, domain 77
#
# Starts `retarget up` on its own domain (bounded by --duration), then per round starts CLIS
# `retarget request` processes at once (vehicles sc-a..sc-d in turn, no --wait: each exits once
# acknowledged; --discovery-timeout $DISCOVERY_TIMEOUT, default 60 s) and waits for them. Prints per round the exit statuses (134 = SIGABRT, the
# assertion) and any assertion line; exit status 1 if any CLI was killed by a signal. Every
# process is ended by its pid.
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
clis=${1:-100}
rounds=${2:-3}
domain=${3:-77}
discovery_timeout=${DISCOVERY_TIMEOUT:-60}  # 100 participants starting at once on 2 cores take more than the default 5 s
cli=${RETARGET_CLI:-$here/build/tools/retarget}
work=$(mktemp -d "${TMPDIR:-/tmp}/retarget-storm.XXXXXX")
export RETARGET_STATE_DIR=$work/state

"$cli" up --domain-id "$domain" --duration $((60 + 40 * rounds)) >"$work/up.log" 2>&1 &
up_pid=$!
cleanup() {
  kill -TERM "$up_pid" 2>/dev/null || true
  wait "$up_pid" 2>/dev/null || true
}
trap cleanup EXIT
for _ in $(seq 1 150); do
  grep -q '\[up\] all ready' "$work/up.log" && break
  sleep 0.2
done
grep -q '\[up\] all ready' "$work/up.log" || { echo "the system did not start:"; cat "$work/up.log"; exit 3; }

signalled=0
vehicles=(sc-a sc-b sc-c sc-d)
for round in $(seq 1 "$rounds"); do
  pids=()
  start=$(date +%s.%N)
  for i in $(seq 1 "$clis"); do
    v=${vehicles[$((i % 4))]}
    "$cli" request --domain-id "$domain" --vehicle "$v" --psi-deg $((10 + i % 80)) --discovery-timeout "$discovery_timeout" \
      >"$work/cli-$round-$i.out" 2>"$work/cli-$round-$i.err" &
    pids+=($!)
  done
  declare -A codes=()
  for pid in "${pids[@]}"; do
    rc=0
    wait "$pid" || rc=$?
    codes[$rc]=$(( ${codes[$rc]:-0} + 1 ))
    [ "$rc" -ge 128 ] && signalled=$((signalled + 1))
  done
  end=$(date +%s.%N)
  summary=""
  for rc in "${!codes[@]}"; do summary+=" exit $rc: ${codes[$rc]}"; done
  asserts=$(cat "$work"/cli-"$round"-*.err | grep -c 'Assertion' || true)
  printf 'round %d: %d CLIs in %.1f s;%s; assertion lines %d\n' "$round" "$clis" "$(echo "$end - $start" | bc)" \
    "$summary" "$asserts"
  cat "$work"/cli-"$round"-*.err | grep 'Assertion' | sort | uniq -c || true
  unset codes
done
grep -E 'Assertion|terminate' "$work/up.log" || true
echo "logs: $work"
[ "$signalled" -eq 0 ]
