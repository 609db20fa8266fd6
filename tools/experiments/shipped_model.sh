#!/usr/bin/env bash
# Makes the model camdepth ships (models/camdepth-fastdepth-unet.safetensors) and evaluates it
# on the model card's synthetic test set: the FastDepth-encoder CAM-Conv U-Net from FastDepth's
# NYU-trained encoder, trained on renders only (real_camera_model.sh --renders-only: 2,400
# steps, every real camera held out), stored as F16 with its id and version.
# usage: tools/experiments/shipped_model.sh RUN_DIR [--tiny]
# Needs ../shared/pretrained (CAMDEPTH_SHARED_DIR points elsewhere). A killed run resumes from
# its last checkpoint when started again with the same RUN_DIR. --tiny is the CI
# configuration: a few steps, to show that the recipe runs. The model is
# RUN_DIR/final.safetensors: copy it to models/ to ship it.
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
run=${1:?usage: shipped_model.sh RUN_DIR [--tiny]}
tiny=${2:-}
[[ -z $tiny || $tiny == --tiny ]] || { echo "shipped_model.sh: unknown option $tiny" >&2; exit 2; }
bin=${CAMDEPTH_BIN:-$root/build}
steps=2400
if [[ -n $tiny ]]; then steps=3; fi

"$root/tools/experiments/real_camera_model.sh" "$run/renders" --renders-only "$steps" ${tiny}
"$bin/camdepth" model import "$run/renders/model.safetensors" \
  --arch "$root/models/arch/fastdepth-unet.json" --out "$run/final.safetensors" \
  --version "renders-$steps" --f16
"$root/tools/experiments/eval_shipped.sh" "$run/final.safetensors" "$run" ${tiny}
