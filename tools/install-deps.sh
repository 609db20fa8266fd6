#!/usr/bin/env bash
# Installs the Debian packages camdepth builds and tests with, skipping what is present.
set -euo pipefail
packages=(
  build-essential cmake pkg-config clang-format clang-14 libclang-rt-14-dev
  pocl-opencl-icd ocl-icd-opencl-dev opencl-headers opencl-clhpp-headers clinfo
  libopencv-dev libcpp-httplib-dev libssl-dev openssl nlohmann-json3-dev libyaml-cpp-dev libpugixml-dev zlib1g-dev libzip-dev sweethome3d-furniture
  libcli11-dev groff-base nginx chromium libgtest-dev libbenchmark-dev jq file
  python3 python3-jsonschema python3-yaml systemd dpkg-dev curl
  imagemagick  # tools/experiments/photometric_probe.sh changes the real frames' look with it
  python3-numpy python3-opencv  # tools/experiments/real_scale_stretch.py reads the depth maps with them
)
# libtorch is for training, reference tests and the libtorch comparison only; the engine never
# links it. Debian's libtorch takes the system BLAS: OpenBLAS (OpenMP build, sharing libtorch's
# threads) instead of the reference BLAS, which runs its up-convolutions at 3 GFLOP/s.
if [ "${CAMDEPTH_WITH_TORCH:-1}" = 1 ]; then packages+=(libtorch-dev libopenblas0-openmp); fi

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
sudo_cmd=()
[ "$(id -u)" = 0 ] || sudo_cmd=(sudo)
updated=0
if [ ${#missing[@]} -gt 0 ]; then
  echo "installing: ${missing[*]}" >&2
  "${sudo_cmd[@]}" apt-get update -qq
  updated=1
  DEBIAN_FRONTEND=noninteractive "${sudo_cmd[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

# The renderer's photographic floor and wall textures are in Sweet Home 3D's jar. Installing the
# package would pull in a Java runtime the renderer never uses, so only the jar is taken from it.
jar=/usr/local/share/camdepth/sweethome3d/sweethome3d.jar
if [ ! -s "$jar" ]; then
  work=$(mktemp -d)
  trap 'rm -rf "$work"' EXIT
  if ! (cd "$work" && apt-get download -qq sweethome3d 2>/dev/null); then
    [ "$updated" = 1 ] || "${sudo_cmd[@]}" apt-get update -qq
    (cd "$work" && apt-get download -qq sweethome3d)
  fi
  "${sudo_cmd[@]}" mkdir -p "$(dirname "$jar")"
  dpkg-deb --fsys-tarfile "$work"/sweethome3d_*.deb |
    tar -x -O ./usr/share/sweethome3d/sweethome3d.jar >"$work/sweethome3d.jar"
  "${sudo_cmd[@]}" install -m 0644 "$work/sweethome3d.jar" "$jar"
  echo "installed $jar (Sweet Home 3D's textures)" >&2
fi

# The browser test of the web page (tests/web): Debian's chromium (above), driven by
# playwright-core from npm at the version tests/web/package-lock.json pins. Node and npm come
# from Debian unless the machine has them already.
if ! command -v node >/dev/null || ! command -v npm >/dev/null; then
  [ "$updated" = 1 ] || "${sudo_cmd[@]}" apt-get update -qq
  DEBIAN_FRONTEND=noninteractive "${sudo_cmd[@]}" apt-get install -y -qq --no-install-recommends nodejs npm
fi
web=$(cd "$(dirname "$0")/../tests/web" && pwd)
if [ ! -f "$web/node_modules/playwright-core/package.json" ]; then
  (cd "$web" && npm ci --no-audit --no-fund --loglevel=error)
fi
