#!/usr/bin/env bash
# Installs every Debian 12 package the project needs. Idempotent: packages already
# present are skipped, so a second run does nothing but check. Must run as root.
#   --with-ipopt   also coinor-libipopt-dev, for the benchmark-only IPOPT baseline
#                  (retarget_bench_ipopt_baseline; re-run cmake after installing it)
set -euo pipefail

packages=(
  build-essential cmake pkg-config
  libfastrtps-dev libfastcdr-dev fastddsgen fastdds-tools
  libsundials-dev libnlopt-cxx-dev libnlopt-dev libeigen3-dev
  libyaml-cpp-dev libcli11-dev nlohmann-json3-dev libspdlog-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  python3-numpy python3-matplotlib
  openssl
  iproute2 nftables faketime dpkg-dev binutils
  clang libclang-rt-14-dev
)
for arg in "$@"; do
  case "$arg" in
    --with-ipopt) packages+=(coinor-libipopt-dev) ;;
    *) echo "install-deps: unknown option $arg (known: --with-ipopt)" >&2; exit 2 ;;
  esac
done

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q 'install ok installed'; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#packages[@]} packages present"
  exit 0
fi

if [ "$(id -u)" -ne 0 ]; then
  echo "install-deps: missing packages: ${missing[*]}" >&2
  echo "install-deps: run this script as root (it uses apt-get)" >&2
  exit 1
fi

echo "install-deps: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
apt-get update -qq
apt-get install -y -qq --no-install-recommends "${missing[@]}"
