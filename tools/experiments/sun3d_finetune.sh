#!/usr/bin/env bash
# The shipped model fine-tuned 3,000 steps on the long run's last render mix with one SUN3D
# fragment (real Asus Xtion frames of an office; fragment 1 unless --fragment 2) as one of nine
# equally likely sources, about 11% of the samples; the other fragment, the D4xx and the F200
# held out and validated every 500 steps (docs/EXPERIMENTS.md, "One real office sequence in
# training"). Needs ../shared.
# usage: tools/experiments/sun3d_finetune.sh RUN_DIR [--fragment 1|2] [--tiny]; it resumes from
# its last checkpoint when started again. --tiny: three steps and one frame a validation (CI).
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
run=${1:?usage: sun3d_finetune.sh RUN_DIR [--fragment 1|2] [--tiny]}
shift
steps=3000 every=100 validate_every=500 limit=() trained=1
while [[ $# -gt 0 ]]; do
  case $1 in
    --tiny) steps=3 every=2 validate_every=2 limit=(--validate-limit 1) ;;
    --fragment)
      trained=${2:-}
      [[ $trained == 1 || $trained == 2 ]] || { echo "sun3d_finetune.sh: --fragment is 1 or 2" >&2; exit 2; }
      shift ;;
    *) echo "sun3d_finetune.sh: unknown option $1" >&2; exit 2 ;;
  esac
  shift
done
held_out=$((3 - trained))
bin=${CAMDEPTH_BIN:-$root/build}
real=${CAMDEPTH_SHARED_DIR:-$root/../shared}/data/real
[[ -d $real/sun3d_xtion ]] || { echo "sun3d_finetune.sh: $real/sun3d_xtion is missing" >&2; exit 2; }
render='render:?hfov=40,100&pp=0.12&scenes=1000000&spp=1&furnished=0.5&tabletop=0.3&shelf=0.15&bins=1&groceries=1'
data=()
for i in 1 2 3 4 5 6 7 8; do data+=(--data "$render"); done
exec "$bin/camdepth-train" --init-model "$root/models/camdepth-fastdepth-unet.safetensors" "${data[@]}" \
  --data "generic:$real/sun3d_xtion?prefix=frag${trained}_" \
  --sizes 256x192,192x256,320x240,240x320,224x224,320x192 --batch-pixels 196608 \
  --scale-range 1,1.5 --render-augment 0.5 --lr 1e-4 --warmup 200 --schedule cosine \
  --steps "$steps" --checkpoint-every "$every" --threads 2 --seed 21 --out "$run" --average 0.999 \
  --validate "sun3d-fragment-$held_out=generic:$real/sun3d_xtion?prefix=frag${held_out}_" \
  --validate "realsense-d4xx=generic:$real/realsense_d4xx_unseenobj" \
  --validate "realsense-f200=generic:$real/realsense_f200_apc" --validate-every "$validate_every" "${limit[@]}"
