#!/usr/bin/env bash
# The main job: install what is missing, build, start planner + executor + plant_sim
# (`retarget up`), retarget vehicle sc-c (model C) to Psi = 90 deg, print the report, record
# the telemetry and plot it, then stop every process it started (by pid).
#
#   bash scripts/demo.sh                      defaults below
#   VEHICLE=sc-d PSI_DEG=135 bash scripts/demo.sh
#   DOMAIN_ID=7 OUT_DIR=/tmp/demo bash scripts/demo.sh
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
vehicle=${VEHICLE:-sc-c}
psi_deg=${PSI_DEG:-90}
domain=${DOMAIN_ID:-$(( ($$ % 200) + 20 ))}
out_dir=${OUT_DIR:-$here/out}

BUILD_DIR="$here/build" bash "$here/scripts/build.sh"
retarget="$here/build/tools/retarget"
mkdir -p "$out_dir"

up_log="$out_dir/up.log"
pids=()
cleanup() {
  for pid in "${pids[@]}"; do
    kill -TERM "$pid" 2>/dev/null || true
  done
  for pid in "${pids[@]}"; do
    wait "$pid" 2>/dev/null || true
  done
}
trap cleanup EXIT

echo "== starting the system on DDS domain $domain (log: $up_log) =="
"$retarget" up --domain-id "$domain" --duration 300 >"$up_log" 2>&1 &
pids+=($!)
for _ in $(seq 1 200); do
  grep -q "all ready" "$up_log" && break
  if ! kill -0 "${pids[0]}" 2>/dev/null; then
    cat "$up_log" >&2
    echo "demo: the processes did not start" >&2
    exit 1
  fi
  sleep 0.1
done
grep "\[up\]" "$up_log"

csv="$out_dir/retarget-$vehicle.csv"
"$retarget" record --domain-id "$domain" --vehicle "$vehicle" --out "$csv" --until-final --duration 120 &
record_pid=$!
pids+=($record_pid)
sleep 1  # let the recorder's readers match before the request goes out

echo "== retarget $vehicle to Psi = $psi_deg deg =="
status=0
"$retarget" request --domain-id "$domain" --vehicle "$vehicle" --psi-deg "$psi_deg" --wait --timeout 120 || status=$?

wait "$record_pid" || true
echo "== plot =="
"$retarget" plot "$csv" --out "$out_dir/retarget-$vehicle.png" --vehicle "$vehicle" || status=1
echo "telemetry: $csv"
echo "plot:      $out_dir/retarget-$vehicle.png"
echo "processes' log: $up_log"
exit "$status"
