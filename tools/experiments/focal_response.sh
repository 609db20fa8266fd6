#!/usr/bin/env bash
# How a model answers the camera it is told, in two tables (OUT_DIR/focal_response.md):
#   focal exponent: the same real frames with fx and fy told 0.67 and 1.5 times their value;
#     a network that reads metric scale through the focal length answers 1.5 times as far at
#     1.5 f, an exponent k of 1 in depth ∝ f^k (the median predicted/true ratio of the full
#     frames, at most 20 a source);
#   fields of view: unseen furnished renders of table-tops, shelves and rooms in four bands of
#     horizontal field of view, abs.rel with the scale-invariant error beside it, so that a
#     band's loss of scale shows apart from its loss of shape.
# usage: tools/experiments/focal_response.sh OUT_DIR MODEL.safetensors... [--tiny]
# Needs ../shared/data/real (CAMDEPTH_SHARED_DIR points elsewhere). --tiny: 2 frames and 1
# render a cell.
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
out=${1:?usage: focal_response.sh OUT_DIR MODEL... [--tiny]}
shift
bin=${CAMDEPTH_BIN:-$root/build}
real=${CAMDEPTH_SHARED_DIR:-$root/../shared}/data/real
models=() frames=20 scenes=30
for m in "$@"; do
  if [[ $m == --tiny ]]; then frames=2 scenes=1; else models+=("$m"); fi
done
[[ ${#models[@]} -gt 0 ]] || { echo "focal_response.sh: no model given" >&2; exit 2; }
[[ -d $real ]] || { echo "focal_response.sh: $real is missing" >&2; exit 2; }
range=(--min-depth 0.2 --max-depth 10)
# name=directory?query of ../shared/data/real; SUN3D's first sequence stands for the Xtion.
sources=("realsense-d4xx=realsense_d4xx_unseenobj" "realsense-f200=realsense_f200_apc"
  "sun3d-fragment-1=sun3d_xtion?prefix=frag1_")
scales=(0.67 1 1.5)
bands=(25,32 40,48 60,75 85,100)
views=(tabletop=1 shelf=1 close=0)

# A copy of a source whose intrinsics say fx and fy times SCALE; the frames are links.
told_wrong() {
  local dir=$1 scale=$2 copy=$3
  mkdir -p "$copy"
  ln -sfn "$real/$dir/rgb" "$copy/rgb"
  ln -sfn "$real/$dir/depth" "$copy/depth"
  python3 - "$real/$dir/intrinsics.json" "$scale" "$copy/intrinsics.json" <<'PY'
import json, sys
k = json.load(open(sys.argv[1]))
k["fx"] *= float(sys.argv[2])
k["fy"] *= float(sys.argv[2])
json.dump(k, open(sys.argv[3], "w"), indent=1)
PY
}

for m in "${models[@]}"; do
  name=$(basename "$m" .safetensors)
  mkdir -p "$out/$name"
  for s in "${sources[@]}"; do
    src=${s%%=*} dir=${s#*=} query=
    if [[ $dir == *\?* ]]; then query="?${dir#*\?}" dir=${dir%%\?*}; fi
    for k in "${scales[@]}"; do
      json=$out/$name/$src.f$k.json
      [[ -f $json ]] && continue  # done in an earlier run
      where=$real/$dir
      if [[ $k != 1 ]]; then where=$out/sources/$dir-f$k; told_wrong "$dir" "$k" "$where"; fi
      "$bin/camdepth" consistency --model "$m" --data "generic:$where$query" "${range[@]}" \
        --limit "$frames" --json "$json.tmp" >/dev/null
      mv "$json.tmp" "$json"
    done
  done
  for v in "${views[@]}"; do
    for b in "${bands[@]}"; do
      json=$out/$name/${v%%=*}.hfov$b.json
      [[ -f $json ]] && continue
      spec="synth:?seed=77&scenes=$scenes&views=1&sizes=320x240&hfov=$b&pp=0.05&spp=1"
      "$bin/camdepth" eval --model "$m" --data "$spec&furnished=1&$v" "${range[@]}" \
        --json "$json.tmp" >/dev/null
      mv "$json.tmp" "$json"
    done
  done
done
python3 "$root/tools/experiments/focal_response_table.py" "$out" "${models[@]}" \
  >"$out/focal_response.md"
cat "$out/focal_response.md"
