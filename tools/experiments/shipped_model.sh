#!/usr/bin/env bash
# Makes the model camdepth ships (models/camdepth-fastdepth-unet.safetensors) and evaluates it
# on the model card's synthetic test set: issue 15's long run (long_model.sh, whose header says
# what it trains), the FastDepth-encoder CAM-Conv U-Net from FastDepth's NYU-trained encoder,
# 57,000 steps on renders only (every real camera held out), its weight average stored as F16
# with its id and version long-57000.
# usage: tools/experiments/shipped_model.sh RUN_DIR [--until STEP] [--tiny]
# Needs ../shared/pretrained (CAMDEPTH_SHARED_DIR points elsewhere). A killed run resumes from
# its last checkpoint when started again with the same RUN_DIR; on two cores the whole run
# takes about ten hours. --tiny is the CI configuration: a few steps, to show that the recipe
# runs. The model is RUN_DIR/final.safetensors: copy it to models/ to ship it.
set -euo pipefail
exec "$(dirname "$0")/long_model.sh" "$@"
