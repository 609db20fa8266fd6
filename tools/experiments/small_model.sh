#!/usr/bin/env bash
# Trains camdepth-small (models/camdepth-small.safetensors, the model camdepth shipped before
# the FastDepth-encoder U-Net; models/README.md compares them) from random weights on rendered
# data over a wide range of cameras, then evaluates it on the fixed synthetic test set of the
# model card.
# usage: tools/experiments/small_model.sh RUN_DIR [--tiny]
# Three phases: from scratch with a high learning rate, then a second cosine cycle at half of it
# from the first phase's export, then a longer third cycle (warm restart) from the second's. A killed run resumes where its last checkpoint left it when
# started again with the same RUN_DIR; a finished phase is not redone. --tiny is the CI
# configuration: a few steps, to show that the recipe runs. The model is RUN_DIR/final.safetensors.
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
run=${1:?usage: small_model.sh RUN_DIR [--tiny]}
tiny=${2:-}
bin=${CAMDEPTH_BIN:-$root/build}
steps1=2400 steps2=1600 steps3=3600
if [[ $tiny == --tiny ]]; then steps1=3 steps2=2 steps3=2; fi

# Every side from 160 to 640 px and aspect ratios from 0.5 to 2; each batch holds about the
# pixels of four 256x192 images, so large sizes get small batches. Fields of view 40-100
# degrees, principal points up to 12% of the size off centre, and the rescale-and-crop camera
# augmentation on half of the samples.
sizes=160x320,320x160,240x160,160x240,192x256,256x192,224x224,320x240,240x320,384x192,192x384
sizes+=,320x320,448x256,256x448,512x384,384x512,640x320,320x640,640x480,480x640
common=(--data 'render:?hfov=40,100&pp=0.12&scenes=1000000&spp=1' --sizes "$sizes"
  --batch-pixels 196608 --schedule cosine --scale-range 1,1.5 --render-augment 0.5 --threads 1
  --checkpoint-every 50)
if [[ ! -f $run/model.safetensors ]]; then
  "$bin/camdepth-train" --arch "$root/models/arch/small.json" "${common[@]}" --steps "$steps1" \
    --lr 4e-4 --warmup 100 --seed 11 --out "$run"
fi
if [[ ! -f $run/finetune/model.safetensors ]]; then
  "$bin/camdepth-train" --init-model "$run/model.safetensors" "${common[@]}" --steps "$steps2" \
    --lr 2e-4 --warmup 50 --seed 12 --out "$run/finetune"
fi
if [[ ! -f $run/phase3/model.safetensors ]]; then
  "$bin/camdepth-train" --init-model "$run/finetune/model.safetensors" "${common[@]}" \
    --steps "$steps3" --lr 3e-4 --warmup 50 --seed 13 --out "$run/phase3"
fi
cp "$run/phase3/model.safetensors" "$run/final.safetensors"
"$root/tools/experiments/eval_shipped.sh" "$run/final.safetensors" "$run" ${tiny}
