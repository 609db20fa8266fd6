#!/usr/bin/env bash
# What a model reads as depth: each real source of ../shared/data/real written again with one
# photometric change to every RGB image (depth and intrinsics kept), scored with camdepth eval
# (0.2-10 m). Prints a Markdown table of abs.rel, one row per change, one column per source
# (SUN3D per fragment). Needs ImageMagick's convert (apt-get install imagemagick).
# usage: tools/experiments/photometric_probe.sh MODEL [WORK_DIR] [--changes "none desat ..."]
# WORK_DIR (default: a temporary folder) keeps the changed images, so a second model is quick.
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
model=${1:?usage: photometric_probe.sh MODEL [WORK_DIR] [--changes LIST]}
shift
work="" changes="none desat sat dark bright lowcon hicon blur1 blur2 sharpen noise halfres"
while [[ $# -gt 0 ]]; do
  case $1 in
    --changes) changes=${2:?--changes needs a list}; shift ;;
    -*) echo "photometric_probe.sh: unknown option $1" >&2; exit 2 ;;
    *) work=$1 ;;
  esac
  shift
done
bin=${CAMDEPTH_BIN:-$root/build}
real=$(cd "${CAMDEPTH_SHARED_DIR:-$root/../shared}/data/real" 2>/dev/null && pwd) ||
  { echo "photometric_probe.sh: no real frames (../shared/data/real)" >&2; exit 2; }
if ! convert -version >/dev/null 2>&1; then
  echo "photometric_probe.sh: needs ImageMagick (apt-get install imagemagick)" >&2
  exit 2
fi
[[ -f $model ]] || { echo "photometric_probe.sh: $model is missing" >&2; exit 2; }
[[ -n $work ]] || { work=$(mktemp -d); trap 'rm -rf "$work"' EXIT; }
declare -A change=(
  [none]="" [desat]="-modulate 100,40" [sat]="-modulate 100,160"
  [dark]="-evaluate multiply 0.6" [bright]="-evaluate multiply 1.4"
  [lowcon]="+level 20%,80%" [hicon]="-level 15%,85%"
  [blur1]="-gaussian-blur 0x1" [blur2]="-gaussian-blur 0x2" [sharpen]="-unsharp 0x1.5+1.5+0"
  [noise]="-attenuate 0.6 +noise Gaussian" [halfres]="-resize 50% -resize 200%"
)
for c in $changes; do
  [[ -v change[$c] ]] || { echo "photometric_probe.sh: unknown change $c (${!change[*]})" >&2; exit 2; }
done
columns=("realsense_d4xx_unseenobj:" "realsense_f200_apc:" "sun3d_xtion:frag1_" "sun3d_xtion:frag2_")
echo "| change | D4xx | F200 | SUN3D 1 | SUN3D 2 |"
echo "| --- | ---: | ---: | ---: | ---: |"
for c in $changes; do
  row="| $c (\`${change[$c]:-as recorded}\`) |"
  for col in "${columns[@]}"; do
    src=${col%%:*} prefix=${col#*:} dir=$work/$src-$c
    if [[ ! -f $dir/done ]]; then
      rm -rf "$dir" && mkdir -p "$dir/rgb"
      cp "$real/$src/intrinsics.json" "$dir/" && ln -s "$real/$src/depth" "$dir/depth"
      for f in "$real/$src"/rgb/*; do
        # shellcheck disable=SC2086 # the change is a list of convert options
        convert "$f" ${change[$c]} "PNG24:$dir/rgb/$(basename "${f%.*}").png"
      done
      touch "$dir/done"
    fi
    spec="generic:$dir"
    [[ -z $prefix ]] || spec+="?prefix=$prefix"
    "$bin/camdepth" eval --model "$model" --data "$spec" --min-depth 0.2 --max-depth 10 \
      --json "$work/eval.json" >/dev/null 2>"$work/eval.log" || { cat "$work/eval.log" >&2; exit 1; }
    row+=" $(python3 -c 'import json, sys; print("%.3f" % json.load(open(sys.argv[1]))["overall"]["abs_rel"])' "$work/eval.json") |"
  done
  echo "$row"
done
