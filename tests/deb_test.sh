#!/usr/bin/env bash
# The .deb as CPack builds it (tools/make-deb.sh): its Debian dependencies, its files, its
# conffile, and the unit inside it passing systemd-analyze verify.
# usage: tests/deb_test.sh WORK_DIR MODEL_FILE [BUILD_DIR]
#   MODEL_FILE: the shipped model's file name. BUILD_DIR: a built tree configured with
#   -DCMAKE_INSTALL_PREFIX=/usr, packaged as it is (CI's Release tree) instead of building one.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
work=$1
model=${2:?usage: deb_test.sh WORK_DIR MODEL_FILE [BUILD_DIR]}
tree=${3:-}
mkdir -p "$work"
if [ -n "$tree" ]; then
  rm -rf "$work/pkg"
  (cd "$work" && cpack -G DEB --config "$tree/CPackConfig.cmake" -B "$work/pkg") \
    >"$work/make-deb.log" 2>&1 || { cat "$work/make-deb.log"; exit 1; }
  deb=$(ls "$work"/pkg/camdepth_*.deb)
else
  deb=$("$root/tools/make-deb.sh" "$work/tree" 2>"$work/make-deb.log" | tail -1) ||
    { cat "$work/make-deb.log"; exit 1; }
fi
fail() { echo "deb_test: $*" >&2; exit 1; }
info=$(dpkg-deb -I "$deb")
for dep in 'pocl-opencl-icd | opencl-icd' libopencv-core406 libopencv-imgcodecs406 \
  libcpp-httplib0.11 ocl-icd-libopencl1; do
  grep -q "Depends:.*$dep" <<<"$info" || fail "Depends lacks $dep"
done
contents=$(dpkg-deb -c "$deb")
for f in ./usr/bin/camdepthd ./usr/bin/camdepth-client ./usr/bin/camdepth \
  ./usr/lib/systemd/system/camdepthd.service ./usr/lib/sysusers.d/camdepth.conf \
  ./etc/camdepth/camdepthd.conf ./usr/share/camdepth/models/$model \
  ./usr/include/camdepth/client.h ./usr/lib/x86_64-linux-gnu/cmake/camdepth/camdepthConfig.cmake; do
  grep -q " $f\$" <<<"$contents" || fail "the package lacks $f"
done
rm -rf "$work/control" "$work/root"
dpkg-deb -e "$deb" "$work/control"
grep -qx /etc/camdepth/camdepthd.conf "$work/control/conffiles" || fail "the config is no conffile"
dpkg-deb -x "$deb" "$work/root"
grep -qx "model = /usr/share/camdepth/models/$model" \
  "$work/root/etc/camdepth/camdepthd.conf" || fail "the config does not name the installed model"
unit=$work/camdepthd.service
sed "s|^ExecStart=/usr/bin/camdepthd|ExecStart=$work/root/usr/bin/camdepthd|" \
  "$work/root/usr/lib/systemd/system/camdepthd.service" >"$unit"
grep -q '^ExecStart=.* --config /etc/camdepth/camdepthd.conf$' "$unit" || fail "ExecStart"
systemd-analyze verify "$unit"
echo "deb_test: $deb is complete"
