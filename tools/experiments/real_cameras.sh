#!/usr/bin/env bash
# The real-camera table of the model card: every model given, on every source of
# ../shared/data/real (SUN3D split by sequence), beside the two floors (a constant 2.5 m and
# each image's true median depth), with camera consistency (the spread of the median scale
# over six crops and resizes of each frame). Writes OUT_DIR/<model>/<source>.{eval,consistency}.json
# and OUT_DIR/real_cameras.md.
# usage: tools/experiments/real_cameras.sh OUT_DIR MODEL.safetensors... [--tiny]
# Needs ../shared/data/real (CAMDEPTH_SHARED_DIR points elsewhere). --tiny: 2 frames a source.
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
out=${1:?usage: real_cameras.sh OUT_DIR MODEL... [--tiny]}
shift
bin=${CAMDEPTH_BIN:-$root/build}
real=${CAMDEPTH_SHARED_DIR:-$root/../shared}/data/real
models=() limit=()
for m in "$@"; do
  if [[ $m == --tiny ]]; then limit=(--limit 2); else models+=("$m"); fi
done
[[ ${#models[@]} -gt 0 ]] || { echo "real_cameras.sh: no model given" >&2; exit 2; }
[[ -d $real ]] || { echo "real_cameras.sh: $real is missing" >&2; exit 2; }
# name=spec; the F200's depth below 0.2 m is outside its specification, so every source is
# scored from 0.2 to 10 m.
sources=("sun3d-fragment-1=generic:$real/sun3d_xtion?prefix=frag1_"
  "sun3d-fragment-2=generic:$real/sun3d_xtion?prefix=frag2_"
  "realsense-d4xx=generic:$real/realsense_d4xx_unseenobj"
  "realsense-f200=generic:$real/realsense_f200_apc")
range=(--min-depth 0.2 --max-depth 10)
for m in "${models[@]}"; do
  name=$(basename "$m" .safetensors)
  mkdir -p "$out/$name"
  for s in "${sources[@]}"; do
    src=${s%%=*} spec=${s#*=}
    [[ -f $out/$name/$src.consistency.json ]] && continue  # done in an earlier run
    "$bin/camdepth" eval --model "$m" --data "$spec" "${range[@]}" "${limit[@]}" \
      --json "$out/$name/$src.eval.json" >/dev/null
    "$bin/camdepth" consistency --model "$m" --data "$spec" "${range[@]}" "${limit[@]}" \
      --json "$out/$name/$src.consistency.json.tmp" >/dev/null
    mv "$out/$name/$src.consistency.json.tmp" "$out/$name/$src.consistency.json"
  done
done
python3 "$root/tools/experiments/real_cameras_table.py" "$out" "${models[@]}" >"$out/real_cameras.md"
cat "$out/real_cameras.md"
