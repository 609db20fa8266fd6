#!/usr/bin/env bash
# The shipped model fine-tuned 3,000 steps on the long run's last render mix with SUN3D fragment 1
# (real Asus Xtion frames of an office) as one of nine equally likely sources, about 11% of the
# samples; SUN3D fragment 2, the D4xx and the F200 held out and validated every 500 steps
# (docs/EXPERIMENTS.md, "One real office sequence in training"). Needs ../shared.
# usage: tools/experiments/sun3d_fragment1_finetune.sh RUN_DIR [--tiny]; it resumes from its
# last checkpoint when started again. --tiny: three steps and one frame a validation (CI).
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
run=${1:?usage: sun3d_fragment1_finetune.sh RUN_DIR [--tiny]}
steps=3000 every=100 validate_every=500 limit=()
case ${2:-} in
  "") ;;
  --tiny) steps=3 every=2 validate_every=2 limit=(--validate-limit 1) ;;
  *) echo "sun3d_fragment1_finetune.sh: unknown option $2" >&2; exit 2 ;;
esac
bin=${CAMDEPTH_BIN:-$root/build}
real=${CAMDEPTH_SHARED_DIR:-$root/../shared}/data/real
[[ -d $real/sun3d_xtion ]] || { echo "sun3d_fragment1_finetune.sh: $real/sun3d_xtion is missing" >&2; exit 2; }
render='render:?hfov=40,100&pp=0.12&scenes=1000000&spp=1&furnished=0.5&tabletop=0.3&shelf=0.15&bins=1&groceries=1'
data=()
for i in 1 2 3 4 5 6 7 8; do data+=(--data "$render"); done
exec "$bin/camdepth-train" --init-model "$root/models/camdepth-fastdepth-unet.safetensors" "${data[@]}" \
  --data "generic:$real/sun3d_xtion?prefix=frag1_" \
  --sizes 256x192,192x256,320x240,240x320,224x224,320x192 --batch-pixels 196608 \
  --scale-range 1,1.5 --render-augment 0.5 --lr 1e-4 --warmup 200 --schedule cosine \
  --steps "$steps" --checkpoint-every "$every" --threads 2 --seed 21 --out "$run" --average 0.999 \
  --validate "sun3d-fragment-2=generic:$real/sun3d_xtion?prefix=frag2_" \
  --validate "realsense-d4xx=generic:$real/realsense_d4xx_unseenobj" \
  --validate "realsense-f200=generic:$real/realsense_f200_apc" --validate-every "$validate_every" "${limit[@]}"
