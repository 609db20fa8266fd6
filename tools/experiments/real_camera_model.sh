#!/usr/bin/env bash
# Trains the CAM-Conv U-Net with FastDepth's NYU-trained encoder (models/arch/fastdepth-unet.json)
# on renders mixed with real frames, keeping real cameras out for validation:
#   trained on:   renders (half of the samples), SUN3D fragment 1 (Asus Xtion), the RealSense F200
#                 shelf;
#   validated on: SUN3D fragment 2 (the same camera, another sequence) and the RealSense D4xx
#                 tabletop (a camera it never saw);
# or, with --sun3d-fragment N, on renders (eight ninths of the samples) and SUN3D fragment N
# alone, validated on the other fragment, the D4xx and the F200; or, with --f200, on renders
# (eight ninths) and the RealSense F200 shelf alone (BSD-2, the one real source whose licence
# lets a shipped model train on it), validated on both SUN3D fragments and the D4xx.
# usage: tools/experiments/real_camera_model.sh RUN_DIR [--tiny] [--renders-only [STEPS]]
#        [--imagenet] [--furnished F] [--close C] [--tabletop T] [--shelf S] [--bins B]
#        [--groceries G] [--hfov MIN,MAX]
#        [--no-photos] [--scale-range MIN,MAX] [--render-augment P] [--arch FILE]
#        [--average DECAY] [--validate-every N] [--until STEP] [--focal-normalization F]
#        [--init-model MODEL] [--lr LR] [--schedule cosine|constant|step]
#        [--depth-loss inverse|log] [--sun3d-fragment 1|2] [--f200] [--steps N]
#        [--pretrained-encoder] [--freeze-encoder] [--teacher W] [--colour-augment P]
#        [--input-colour rgb|luma] [--standardize-input MEAN,STD|none]
# --renders-only: no real frame in training (every real source is held out), STEPS (2400)
# steps. --imagenet: the MobileNetV2 U-Net (models/arch/mobilenetv2-unet.json) from the
# ImageNet MobileNetV2 encoder instead, its skips rescaled to unit standard deviation (--skip-std 1).
# --furnished F: a fraction F of the rendered scenes are rooms furnished from Sweet Home 3D's
# catalogue (issue 15); --close C: a fraction C of the viewpoints are close views of furniture;
# --tabletop T: a fraction T of the furnished rooms' viewpoints look down at cluttered tops;
# --shelf S: a fraction S of the furnished rooms' viewpoints look into shelf compartments;
# --bins B: a fraction B of the shelving units are picking bins (cardboard, sheet metal, packed);
# --groceries G: a fraction G of the cluttered tops also carry packs, cans, bottles and fruit;
# --hfov MIN,MAX: the rendered cameras' horizontal field of view in degrees (40,100);
# --no-photos: the furnished rooms get procedural materials instead of photographs (the
# texture ablation). --scale-range MIN,MAX and --render-augment P: the trainer's camera
# augmentation, the rescale-and-crop factors (1,1.5) and the share of renders that get it (0.5).
# --arch FILE: another architecture of the same layers (say, one with focal_normalization).
# --average DECAY: validate and export an exponential moving average of the
# weights (camdepth-train --average). --validate-every N: validate every N steps (500).
# --until STEP: end after STEP of the run's steps (camdepth-train --until), so that the same
# RUN_DIR started again, with another mix say, goes on as one run. --focal-normalization F:
# the network predicts for a camera of focal length F px, its output rescaled by f/F
# (camdepth-train --focal-normalization; none, the architecture's, by default).
# --init-model MODEL: start from a trained model's weights and architecture (a fine-tune)
# instead of the pretrained encoder and a fresh decoder. --lr LR: the peak learning rate (2e-4).
# --schedule: how the learning rate follows its warm-up (cosine to zero by default).
# --depth-loss log: the depth term is L1 on log inverse depth, the relative error at every
# distance, instead of the paper's L1 on inverse depth (camdepth-train --depth-loss).
# --steps N: the schedule's length (6,000; 2,400 with --renders-only).
# --pretrained-encoder: with --init-model, the encoder's weights go back to the pretrained
# file's (FastDepth's, or MobileNetV2's with --imagenet), the decoder's stay the model's.
# --freeze-encoder: the encoder keeps the weights it starts with; only the decoder and the
# CAM-Convs train (camdepth-train --freeze-encoder). --teacher W: the pretrained encoder
# (FastDepth's, or MobileNetV2's with --imagenet) as a fixed teacher, its skips' relative
# squared error weighted W in the loss (camdepth-train --teacher-encoder, --teacher-weight).
# --colour-augment P: a share P of the
# samples get random brightness, contrast and saturation (camdepth-train --colour-augment).
# --input-colour luma: the network reads Rec. 601 luma instead of RGB; --standardize-input
# MEAN,STD: each image's values are moved to this mean and spread first (camdepth-train's
# options of the same names; the architecture's, or the initial model's, by default).
# Every 500 steps the checkpoint is validated on the held-out real sources (all four with
# --renders-only) and the log gets their abs.rel (camdepth plot-training draws the curves).
# Needs ../shared (the pretrained FastDepth file and the real frames); CAMDEPTH_SHARED_DIR
# points elsewhere. A killed run resumes from its last checkpoint when started again with the
# same RUN_DIR. The model is RUN_DIR/model.safetensors; RUN_DIR/log.jsonl has every step.
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
run=${1:?usage: real_camera_model.sh RUN_DIR [--tiny] [--renders-only [STEPS]] [--imagenet]}
shift
bin=${CAMDEPTH_BIN:-$root/build}
shared=${CAMDEPTH_SHARED_DIR:-$root/../shared}
real=$shared/data/real
steps=6000 every=100 tiny=0
arch=$root/models/arch/fastdepth-unet.json encoder=$shared/pretrained/fastdepth_nyu.safetensors
until=() focal=() depth_loss=() freeze=() teacher=() colour=() input_reading=() pretrained_encoder=0 init_model="" lr=2e-4 schedule=cosine balance=() furnished=0 close=0 tabletop=0 shelf=0 bins=0 groceries=0 photos=1 scale_range=1,1.5 render_augment=0.5 hfov=40,100 average=() validate_every=500
real_data=(--data "generic:$real/sun3d_xtion?prefix=frag1_" --data "generic:$real/realsense_f200_apc")
renders=2 fragment="" renders_only=0 f200_only=0
while [[ $# -gt 0 ]]; do
  case $1 in
    --tiny) tiny=1 ;;
    --imagenet)
      arch=$root/models/arch/mobilenetv2-unet.json
      encoder=$shared/pretrained/mobilenet_v2_imagenet.safetensors balance=(--skip-std 1) ;;
    --renders-only)
      real_data=() steps=2400 renders_only=1
      if [[ ${2:-} =~ ^[0-9]+$ ]]; then steps=$2; shift; fi ;;
    --furnished) furnished=${2:?--furnished needs a fraction}; shift ;;
    --close) close=${2:?--close needs a fraction}; shift ;;
    --tabletop) tabletop=${2:?--tabletop needs a fraction}; shift ;;
    --shelf) shelf=${2:?--shelf needs a fraction}; shift ;;
    --bins) bins=${2:?--bins needs a fraction}; shift ;;
    --groceries) groceries=${2:?--groceries needs a fraction}; shift ;;
    --hfov) hfov=${2:?--hfov needs MIN,MAX in degrees}; shift ;;
    --scale-range) scale_range=${2:?--scale-range needs MIN,MAX}; shift ;;
    --render-augment) render_augment=${2:?--render-augment needs a probability}; shift ;;
    --arch) arch=${2:?--arch needs a file}; shift ;;
    --average) average=(--average "${2:?--average needs a decay}"); shift ;;
    --validate-every) validate_every=${2:?--validate-every needs a number of steps}; shift ;;
    --until) until=(--until "${2:?--until needs a step}"); shift ;;
    --focal-normalization) focal=(--focal-normalization "${2:?--focal-normalization needs F}"); shift ;;
    --init-model) init_model=${2:?--init-model needs a model file}; shift ;;
    --lr) lr=${2:?--lr needs a learning rate}; shift ;;
    --schedule) schedule=${2:?--schedule needs cosine, constant or step}; shift ;;
    --depth-loss) depth_loss=(--depth-loss "${2:?--depth-loss needs inverse or log}"); shift ;;
    --sun3d-fragment)
      fragment=${2:-}
      [[ $fragment == 1 || $fragment == 2 ]] || { echo "real_camera_model.sh: --sun3d-fragment is 1 or 2" >&2; exit 2; }
      real_data=(--data "generic:$real/sun3d_xtion?prefix=frag${fragment}_") renders=8
      shift ;;
    --f200) real_data=(--data "generic:$real/realsense_f200_apc") renders=8 f200_only=1 ;;
    --steps) steps=${2:?--steps needs a number of steps}; shift ;;
    --pretrained-encoder) pretrained_encoder=1 ;;
    --freeze-encoder) freeze=(--freeze-encoder) ;;
    --teacher) teacher=(--teacher-weight "${2:?--teacher needs a weight}"); shift ;;
    --colour-augment) colour=(--colour-augment "${2:?--colour-augment needs a probability}"); shift ;;
    --input-colour) input_reading+=(--input-colour "${2:?--input-colour needs rgb or luma}"); shift ;;
    --standardize-input)
      input_reading+=(--standardize-input "${2:?--standardize-input needs MEAN,STD or none}"); shift ;;
    --no-photos) photos=0 ;;
    *) echo "real_camera_model.sh: unknown option $1" >&2; exit 2 ;;
  esac
  shift
done
if (( renders_only + (${#fragment} > 0) + f200_only > 1 )); then
  echo "real_camera_model.sh: --renders-only, --sun3d-fragment and --f200 exclude each other" >&2
  exit 2
fi
if [[ $tiny == 1 ]]; then steps=3 every=2; fi
start=(--arch "$arch" --init-encoder "$encoder" "${balance[@]}") starting_weights=("$encoder")
if [[ $pretrained_encoder == 1 && -z $init_model ]]; then
  echo "real_camera_model.sh: --pretrained-encoder needs --init-model (a fresh run starts from it anyway)" >&2
  exit 2
fi
if [[ -n $init_model ]]; then start=(--init-model "$init_model") starting_weights=("$init_model"); fi
[[ ${#teacher[@]} == 0 ]] || teacher+=(--teacher-encoder "$encoder")
if [[ $pretrained_encoder == 1 ]]; then
  start+=(--init-encoder "$encoder") starting_weights+=("$encoder")
fi
for f in "${starting_weights[@]}" "$real/sun3d_xtion" "$real/realsense_f200_apc"; do
  [[ -e $f ]] || { echo "real_camera_model.sh: $f is missing" >&2; exit 2; }
done
render="render:?hfov=$hfov&pp=0.12&scenes=1000000&spp=1"
[[ $furnished == 0 ]] || render+="&furnished=$furnished"
[[ $close == 0 ]] || render+="&close=$close"
[[ $tabletop == 0 ]] || render+="&tabletop=$tabletop"
[[ $shelf == 0 ]] || render+="&shelf=$shelf"
[[ $bins == 0 ]] || render+="&bins=$bins"
[[ $groceries == 0 ]] || render+="&groceries=$groceries"
[[ $photos == 1 ]] || render+="&photos=0"
render_data=()
for ((i = 0; i < renders; i++)); do render_data+=(--data "$render"); done
held_out=2
[[ -z $fragment ]] || held_out=$((3 - fragment))
validate=(--validate "sun3d-fragment-$held_out=generic:$real/sun3d_xtion?prefix=frag${held_out}_"
  --validate "realsense-d4xx=generic:$real/realsense_d4xx_unseenobj")
if [[ -n $fragment ]]; then
  validate+=(--validate "realsense-f200=generic:$real/realsense_f200_apc")
elif [[ $f200_only == 1 ]]; then
  validate+=(--validate "sun3d-fragment-1=generic:$real/sun3d_xtion?prefix=frag1_")
elif [[ $renders_only == 1 ]]; then
  validate+=(--validate "sun3d-fragment-1=generic:$real/sun3d_xtion?prefix=frag1_"
    --validate "realsense-f200=generic:$real/realsense_f200_apc")
fi
if [[ $tiny == 1 ]]; then validate_every=2 validate+=(--validate-limit 1); fi
"$bin/camdepth-train" "${start[@]}" "${freeze[@]}" "${teacher[@]}" "${colour[@]}" "${input_reading[@]}" "${focal[@]}" "${depth_loss[@]}" \
  "${render_data[@]}" "${real_data[@]}" \
  --sizes 256x192,192x256,320x240,240x320,224x224,320x192 --batch-pixels 196608 \
  --scale-range "$scale_range" --render-augment "$render_augment" --lr "$lr" --warmup 200 --schedule "$schedule" \
  --steps "$steps" "${until[@]}" --checkpoint-every "$every" --threads 2 --seed 21 --out "$run" "${average[@]}" \
  "${validate[@]}" --validate-every "$validate_every"
