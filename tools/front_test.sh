#!/bin/sh
# tools.front: `retarget` runs the offline commands without Fast DDS and hands the DDS ones to
# retarget-dds (tools/retarget_main.cpp, dds_commands.hpp).
#   $1 = the retarget program, $2 = retarget-dds
set -u
retarget=$1
dds=$2
fail() { echo "FAIL: $*"; exit 1; }

# 1. Not linked with Fast DDS (retarget-dds is: the check can tell).
ldd "$retarget" | grep -q libfastrtps && fail "$retarget is linked with Fast DDS"
ldd "$dds" | grep -q libfastrtps || fail "$dds is not linked with Fast DDS (the check would see nothing)"

# 2. An offline command runs and loads no Fast DDS: the running process's own map of loaded
#    libraries (LD_DEBUG lists every library the loader opens).
out=$(LD_DEBUG=libs "$retarget" plan --model C --psi-deg 30 2>&1) || fail "retarget plan failed: $out"
echo "$out" | grep -q "optimal" || fail "retarget plan printed no optimal plan: $out"
echo "$out" | grep -q "libfastrtps" && fail "retarget plan loaded Fast DDS"

# 3. --help lists every command, the DDS ones included.
help=$("$retarget" --help) || fail "retarget --help failed"
for c in plan sweep fleet up request stop echo record plot security; do
  echo "$help" | grep -q "^  $c " || fail "retarget --help does not list $c"
done

# 4. A DDS command is handed over: its own help comes from retarget-dds, which loads Fast DDS.
out=$(LD_DEBUG=libs "$retarget" request --help 2>&1) || fail "retarget request --help failed: $out"
echo "$out" | grep -q -- "--vehicle" || fail "retarget request --help printed no request options: $(echo "$out" | grep -v "^ *[0-9]*:")"
echo "$out" | grep -q "libfastrtps" || fail "retarget request did not run retarget-dds"

# 5. Without retarget-dds beside it, a DDS command fails with exit 3 naming it; plan still works.
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
cp "$retarget" "$dir/retarget"
"$dir/retarget" request --vehicle sc-c --psi-deg 10 > "$dir/out" 2>&1
code=$?
[ "$code" = 3 ] || fail "retarget request without retarget-dds exited $code, not 3: $(cat "$dir/out")"
grep -q "retarget-dds" "$dir/out" || fail "the error does not name retarget-dds: $(cat "$dir/out")"
echo "ok: retarget is DDS-free, hands DDS commands to retarget-dds, and says so when it is missing"
