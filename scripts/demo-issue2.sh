#!/usr/bin/env bash
# Issue 2's demo: start the plant simulator and drive sc-a (model A) through the analytic
# minimum-time bang-bang slew of Psi = 90 deg over DDS, printing telemetry and the final
# angles against the analytic answer (t_f = 2 sqrt(2 Psi)). Installs what is missing (as
# root), builds plant_sim and plant_sim_demo, and stops the simulator it started by its pid.
#
#   bash scripts/demo-issue2.sh
#   PSI_DEG=45 REAL_TIME_FACTOR=2 DOMAIN_ID=9 bash scripts/demo-issue2.sh
#   VEHICLE=sc-b bash scripts/demo-issue2.sh        # model B: the shoulder lock's torque is flagged
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
build_dir=${BUILD_DIR:-$here/build}
vehicle=${VEHICLE:-sc-a}
psi_deg=${PSI_DEG:-90}
rtf=${REAL_TIME_FACTOR:-1}
domain=${DOMAIN_ID:-$(( ($$ % 200) + 20 ))}
jobs=${JOBS:-$(nproc)}

bash "$here/scripts/install-deps.sh"
mkdir -p "$build_dir"
cmake -S "$here" -B "$build_dir" -DCMAKE_BUILD_TYPE=RelWithDebInfo >"$build_dir.configure.log" 2>&1 || {
  cat "$build_dir.configure.log" >&2
  exit 1
}
cmake --build "$build_dir" --target plant_sim plant_sim_demo -j"$jobs"

log=$(mktemp -t plant_sim.XXXXXX.log)
"$build_dir/plant_sim/plant_sim" --domain-id "$domain" --config "$here/config" \
  --real-time-factor "$rtf" --duration 120 >"$log" 2>&1 &
sim_pid=$!
cleanup() {
  if kill -0 "$sim_pid" 2>/dev/null; then
    kill -TERM "$sim_pid" 2>/dev/null || true
    wait "$sim_pid" 2>/dev/null || true
  fi
  echo "== plant_sim's output ($log) =="
  cat "$log"
}
trap cleanup EXIT

for _ in $(seq 1 100); do
  grep -q "plant_sim: ready" "$log" && break
  if ! kill -0 "$sim_pid" 2>/dev/null; then
    echo "demo-issue2: plant_sim did not start" >&2
    exit 1
  fi
  sleep 0.1
done

echo "== plant_sim running on DDS domain $domain (pid $sim_pid); slewing $vehicle by $psi_deg deg =="
"$build_dir/plant_sim/plant_sim_demo" --domain-id "$domain" --config "$here/config" \
  --vehicle "$vehicle" --psi-deg "$psi_deg" --timeout 100
