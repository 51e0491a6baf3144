#!/usr/bin/env bash
# Installs the Debian 12 packages hexsort needs to build, test and benchmark.
# Quiet and idempotent: does nothing when everything is already there.
set -euo pipefail
pkgs=(cmake ninja-build g++ ccache libtet1.5-dev libcgal-dev libeigen3-dev libcli11-dev
      nlohmann-json3-dev libgtest-dev libgmock-dev libbenchmark-dev libgmp-dev libmpfr-dev
      python3 python3-numpy python3-scipy python3-meshio)
# `make fuzz` alone needs clang with libFuzzer and a symbolizer (`make test` and
# `make test-asan` use g++ only).
if [ "${1:-}" = "--fuzz" ]; then
  pkgs=(clang libclang-rt-14-dev llvm)
fi
missing=()
for p in "${pkgs[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
[ ${#missing[@]} -eq 0 ] && exit 0
echo "install-deps: installing ${missing[*]}" >&2
sudo=""; [ "$(id -u)" -eq 0 ] || sudo="sudo"
$sudo apt-get update -qq
DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
