#!/usr/bin/env bash
# Installs the Debian packages camdepth builds and tests with, skipping what is present.
set -euo pipefail
packages=(
  build-essential cmake pkg-config clang-format
  pocl-opencl-icd ocl-icd-opencl-dev opencl-headers opencl-clhpp-headers clinfo
  libopencv-dev libcpp-httplib-dev nlohmann-json3-dev zlib1g-dev
  libgtest-dev libbenchmark-dev jq file
  python3 python3-jsonschema python3-yaml systemd dpkg-dev curl
)
# libtorch is for training, reference tests and the libtorch comparison only; the engine never
# links it. Debian's libtorch takes the system BLAS: OpenBLAS (OpenMP build, sharing libtorch's
# threads) instead of the reference BLAS, which runs its up-convolutions at 3 GFLOP/s.
if [ "${CAMDEPTH_WITH_TORCH:-1}" = 1 ]; then packages+=(libtorch-dev libopenblas0-openmp); fi

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then exit 0; fi
echo "installing: ${missing[*]}" >&2
sudo_cmd=()
[ "$(id -u)" = 0 ] || sudo_cmd=(sudo)
"${sudo_cmd[@]}" apt-get update -qq
DEBIAN_FRONTEND=noninteractive "${sudo_cmd[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}"
