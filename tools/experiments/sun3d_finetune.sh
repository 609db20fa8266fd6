#!/usr/bin/env bash
# The shipped model fine-tuned 3,000 steps on the long run's last render mix with one SUN3D
# fragment (real Asus Xtion frames of an office; fragment 1 unless --fragment 2) as one of nine
# equally likely sources, about 11% of the samples; the other fragment, the D4xx and the F200
# held out and validated every 500 steps (docs/EXPERIMENTS.md, "One real office sequence in
# training"): real_camera_model.sh --sun3d-fragment with that recipe. Needs ../shared.
# usage: tools/experiments/sun3d_finetune.sh RUN_DIR [--fragment 1|2] [--tiny]; it resumes from
# its last checkpoint when started again. --tiny: three steps and one frame a validation (CI).
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
run=${1:?usage: sun3d_finetune.sh RUN_DIR [--fragment 1|2] [--tiny]}
shift
fragment=1 tiny=()
while [[ $# -gt 0 ]]; do
  case $1 in
    --tiny) tiny=(--tiny) ;;
    --fragment) fragment=${2:-}; shift ;;
    *) echo "sun3d_finetune.sh: unknown option $1" >&2; exit 2 ;;
  esac
  shift
done
exec "$root/tools/experiments/real_camera_model.sh" "$run" --sun3d-fragment "$fragment" \
  --steps 3000 --furnished 0.5 --tabletop 0.3 --shelf 0.15 --bins 1 --groceries 1 \
  --average 0.999 --init-model "$root/models/camdepth-fastdepth-unet.safetensors" --lr 1e-4 \
  "${tiny[@]}"
