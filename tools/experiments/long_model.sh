#!/usr/bin/env bash
# Makes issue 15's long run (docs/EXPERIMENTS.md, "The long run") from the start, and evaluates
# it on the model card's synthetic test set: the FastDepth-encoder CAM-Conv U-Net from
# FastDepth's NYU-trained encoder, on renders only (every real camera held out), 57,000 steps
# (about 171,000 images) of procedural and furnished rooms with table-top and shelf views; from
# step 23,000 the shelving units are picking bins, and from step 40,700 the cluttered tops carry
# groceries (packs, cans, bottles, fruit) too. The weights are averaged, and the average is
# what is validated every 1,000 steps and exported, stored as F16 with its id and version.
# usage: tools/experiments/long_model.sh RUN_DIR [--until STEP] [--tiny]
# --until STEP: stop after STEP of the 57,000 (the learning rate still follows all of them); the
# same RUN_DIR started again without it goes on. A killed run resumes from its last
# checkpoint. On two cores this takes about ten hours. --tiny is the CI configuration: three
# steps, one of each mix. The model is RUN_DIR/final.safetensors; training
# is in RUN_DIR/renders (its log.jsonl has every step and validation).
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
run=${1:?usage: long_model.sh RUN_DIR [--until STEP] [--tiny]}
shift
bin=${CAMDEPTH_BIN:-$root/build}
steps=57000 until=0 tiny=()
# Where each mix starts (docs/EXPERIMENTS.md, "The long run"), and what it adds.
starts=(0 23000 40700) mixes=("" "--bins 1" "--bins 1 --groceries 1")
while [[ $# -gt 0 ]]; do
  case $1 in
    --tiny) tiny=(--tiny) steps=3 starts=(0 1 2) ;;
    --until) until=${2:?--until needs a step}; shift ;;
    *) echo "long_model.sh: unknown option $1" >&2; exit 2 ;;
  esac
  shift
done
[[ $until == 0 ]] && until=$steps
if ! [[ $until =~ ^[0-9]+$ ]] || ((until < 1 || until > steps)); then
  echo "long_model.sh: --until takes a step from 1 to $steps, not $until" >&2
  exit 2
fi

recipe=(--renders-only "$steps" --furnished 0.5 --tabletop 0.3 --shelf 0.15 --average 0.999
  --validate-every 1000 "${tiny[@]}")
# The step the run is at: the trainer keeps the optimizer state of its last checkpoint only.
at=0
for f in "$run"/renders/optimizer-*.pt; do
  [[ -e $f ]] || continue
  s=${f##*optimizer-} s=${s%.pt}
  if ((s > at)); then at=$s; fi
done
if ((at > until)); then
  echo "long_model.sh: $run/renders is at step $at, past --until $until" >&2
  exit 2
fi
train=$root/tools/experiments/real_camera_model.sh
for i in "${!starts[@]}"; do
  from=${starts[i]} to=${starts[i + 1]:-$steps}
  if ((to > until)); then to=$until; fi
  if ((from < until && at < to)); then
    # shellcheck disable=SC2086  # a mix is several options
    "$train" "$run/renders" "${recipe[@]}" ${mixes[i]} --until "$to"
    at=$to
  fi
done
"$bin/camdepth" model import "$run/renders/model.safetensors" \
  --arch "$root/models/arch/fastdepth-unet.json" --out "$run/final.safetensors" \
  --version "long-$until" --f16
"$root/tools/experiments/eval_shipped.sh" "$run/final.safetensors" "$run" "${tiny[@]}"
