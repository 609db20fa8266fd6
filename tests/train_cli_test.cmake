# The training chain as a user runs it: render views, train a tiny configuration on them,
# evaluate the exported model, and bad input to each command.
file(REMOVE_RECURSE ${WORK_DIR})
file(MAKE_DIRECTORY ${WORK_DIR})

include(${CMAKE_CURRENT_LIST_DIR}/cli_common.cmake)

run(0 ${CAMDEPTH} synth --out ${WORK_DIR}/views --scenes 3 --views 2 --sizes 96x64,64x96 --f 40,70 --pp 0.05 --spp 1)
if(NOT last_output MATCHES "images/s")
  message(FATAL_ERROR "synth did not report its speed:\n${last_output}")
endif()
run(0 ${CAMDEPTH} synth --out ${WORK_DIR}/pano --scenes 1 --views 1 --sizes 64x48 --f 40,40 --panorama 256 --spp 1
    --depth-exr --no-depth-png)
file(GLOB exr_depth ${WORK_DIR}/pano/depth/*.exr)
file(GLOB png_depth ${WORK_DIR}/pano/depth/*.png)
file(GLOB sidecar ${WORK_DIR}/pano/intrinsics/*.json)
list(LENGTH exr_depth n_exr)
list(LENGTH png_depth n_png)
if(NOT n_exr EQUAL 1 OR NOT n_png EQUAL 0 OR NOT sidecar)
  message(FATAL_ERROR "synth --depth-exr --no-depth-png wrote ${n_exr} EXR and ${n_png} PNG depth maps")
endif()

run(0 ${TRAIN} --arch ${SOURCE_DIR}/models/arch/small.json --data generic:${WORK_DIR}/views
    --data "render:?f=40,70&scenes=3&spp=1" --sizes 64x64 --batch 2 --steps 6
    --checkpoint-every 3 --lr 1e-3 --out ${WORK_DIR}/run --threads 2)
foreach(f model.safetensors checkpoint.safetensors log.jsonl)
  if(NOT EXISTS ${WORK_DIR}/run/${f})
    message(FATAL_ERROR "training wrote no ${f}")
  endif()
endforeach()

# Validation during training on a held-out set, and the curves drawn from the log.
run(0 ${TRAIN} --arch ${SOURCE_DIR}/models/arch/small.json --data "render:?f=40,70&scenes=3&spp=1"
    --validate held-out=generic:${WORK_DIR}/views --validate-every 2 --validate-limit 3
    --sizes 64x64 --batch 1 --steps 3 --out ${WORK_DIR}/validated --threads 2)
file(STRINGS ${WORK_DIR}/validated/log.jsonl validation_lines REGEX "\"validation\"")
list(LENGTH validation_lines n_validation)
if(NOT n_validation EQUAL 2 OR NOT validation_lines MATCHES "\"held-out\":{\"abs_rel\"")
  message(FATAL_ERROR "expected validation after steps 2 and 3, got: ${validation_lines}")
endif()
run(0 ${CAMDEPTH} plot-training --log ${WORK_DIR}/validated/log.jsonl --log ${WORK_DIR}/run/log.jsonl
    --label validated --label plain --smooth 2 --out ${WORK_DIR}/curves.png)
if(NOT last_output MATCHES "2 runs, 1 validation curves" OR NOT EXISTS ${WORK_DIR}/curves.png)
  message(FATAL_ERROR "plot-training drew no validation curve:\n${last_output}")
endif()
run(2 ${TRAIN} --arch ${SOURCE_DIR}/models/arch/small.json --data "render:?f=40,70&scenes=3&spp=1"
    --validate generic:${WORK_DIR}/views --out ${WORK_DIR}/x)
run(2 ${TRAIN} --arch ${SOURCE_DIR}/models/arch/small.json --data "render:?f=40,70&scenes=3&spp=1"
    --validate-every 5 --out ${WORK_DIR}/x)
file(WRITE ${WORK_DIR}/not-a-log.jsonl "{\"step\": 1}\nplain words\n{\"step\": 2, \"loss\": 1}\n")
run(2 ${CAMDEPTH} plot-training --log ${WORK_DIR}/not-a-log.jsonl --out ${WORK_DIR}/x.png)
run(1 ${CAMDEPTH} plot-training --log ${WORK_DIR}/missing.jsonl --out ${WORK_DIR}/x.png)

# Depth statistics of rendered and read data, with their figure.
run(0 ${CAMDEPTH} depth-stats --data read=generic:${WORK_DIR}/views
    --data "synth:?seed=2&scenes=2&views=1&sizes=64x48&f=40,40&spp=1" --plot ${WORK_DIR}/depth.png
    --json ${WORK_DIR}/depth.json)
file(READ ${WORK_DIR}/depth.json depth_json)
if(NOT depth_json MATCHES "\"source\": \"read\"" OR NOT depth_json MATCHES "\"near_fraction\""
   OR NOT EXISTS ${WORK_DIR}/depth.png)
  message(FATAL_ERROR "depth-stats wrote:\n${depth_json}")
endif()
run(2 ${CAMDEPTH} depth-stats --plot ${WORK_DIR}/depth.png)
run(2 ${CAMDEPTH} depth-stats --data read=generic:${WORK_DIR}/views --min-depth 5 --max-depth 1)
run(0 ${CAMDEPTH} model info ${WORK_DIR}/run/model.safetensors)

run(0 ${CAMDEPTH} eval --model ${WORK_DIR}/run/model.safetensors --data generic:${WORK_DIR}/views
    --json ${WORK_DIR}/eval.json --markdown ${WORK_DIR}/eval.md)
file(READ ${WORK_DIR}/eval.json eval_json)
# The generic reader takes EXR depth (metres) as well.
run(0 ${CAMDEPTH} eval --model ${WORK_DIR}/run/model.safetensors --data generic:${WORK_DIR}/pano)
foreach(key abs_rel sq_rel rmse rmse_log sc_inv l1_inv "delta_1.25" cameras)
  if(NOT eval_json MATCHES "\"${key}\"")
    message(FATAL_ERROR "eval.json has no ${key}:\n${eval_json}")
  endif()
endforeach()

run(0 ${CAMDEPTH} consistency --model ${WORK_DIR}/run/model.safetensors
    --data "synth:?seed=3&scenes=2&views=1&sizes=160x120&f=100,100&spp=1" --json ${WORK_DIR}/cons.json)
file(READ ${WORK_DIR}/cons.json cons_json)
string(JSON n_cameras LENGTH "${cons_json}" cameras)
string(JSON spread GET "${cons_json}" spread_of_means)
if(NOT n_cameras EQUAL 6 OR spread LESS 1)
  message(FATAL_ERROR "consistency: ${n_cameras} cameras, spread ${spread}:\n${cons_json}")
endif()
run(2 ${CAMDEPTH} consistency --model ${WORK_DIR}/run/model.safetensors --data generic:${WORK_DIR}/views
    --max-depth -1)
run(2 ${CAMDEPTH} consistency --model ${WORK_DIR}/run/model.safetensors --data generic:${WORK_DIR}/views
    --limit 0)

# A network that reads luma, standardized per image: the exported model says so, and runs.
run(0 ${TRAIN} --arch ${SOURCE_DIR}/models/arch/small.json --data generic:${WORK_DIR}/views
    --input-colour luma --standardize-input 0.46,0.225 --sizes 64x64 --batch 1 --steps 1
    --out ${WORK_DIR}/luma --threads 2)
run(0 ${CAMDEPTH} model info ${WORK_DIR}/luma/model.safetensors)
if(NOT last_output MATCHES "\"colour\": \"luma\"" OR NOT last_output MATCHES "\"std\": 0.22")
  message(FATAL_ERROR "the luma model's architecture does not say how it reads pixels:\n${last_output}")
endif()
run(0 ${CAMDEPTH} eval --model ${WORK_DIR}/luma/model.safetensors --data generic:${WORK_DIR}/views)
run(2 ${TRAIN} --arch ${SOURCE_DIR}/models/arch/small.json --data generic:${WORK_DIR}/views --out ${WORK_DIR}/x
    --input-colour hsv)
run(2 ${TRAIN} --arch ${SOURCE_DIR}/models/arch/small.json --data generic:${WORK_DIR}/views --out ${WORK_DIR}/x
    --standardize-input 0.5,0)
run(2 ${TRAIN} --arch ${SOURCE_DIR}/models/arch/small.json --data generic:${WORK_DIR}/views --out ${WORK_DIR}/x --steps -3)
# A teacher needs its weight, and a weight its teacher (the encoder file is not read first).
run(2 ${TRAIN} --arch ${SOURCE_DIR}/models/arch/small.json --data generic:${WORK_DIR}/views --out ${WORK_DIR}/x
    --teacher-weight 5)
run(2 ${TRAIN} --arch ${SOURCE_DIR}/models/arch/small.json --data generic:${WORK_DIR}/views --out ${WORK_DIR}/x
    --teacher-encoder ${WORK_DIR}/none.safetensors --teacher-weight 0)
run(2 ${TRAIN} --arch ${SOURCE_DIR}/models/arch/small.json --data generic:${WORK_DIR}/views --out ${WORK_DIR}/x
    --steps 10 --until 11)
run(2 ${TRAIN} --arch ${SOURCE_DIR}/models/arch/small.json --data generic:${WORK_DIR}/views --out ${WORK_DIR}/x
    --render-augment 2)
run(2 ${TRAIN} --arch ${SOURCE_DIR}/models/arch/small.json --out ${WORK_DIR}/x)
run(2 ${TRAIN} --arch ${SOURCE_DIR}/models/arch/mobilenetv2-unet.json --data generic:${WORK_DIR}/views
    --out ${WORK_DIR}/x --skip-std 0)
# Skip balancing rescales MobileNetV2 streams only.
run(2 ${TRAIN} --arch ${SOURCE_DIR}/models/arch/small.json --data generic:${WORK_DIR}/views
    --out ${WORK_DIR}/x-skip --skip-std 1 --sizes 64x64 --batch 1 --steps 1)
if(NOT last_output MATCHES "MobileNetV2")
  message(FATAL_ERROR "--skip-std on a ResNet-style encoder did not say why:\n${last_output}")
endif()
run(2 ${TRAIN} --arch ${SOURCE_DIR}/models/arch/small.json --data "kinect:/dev/null" --out ${WORK_DIR}/x)
run(1 ${TRAIN} --arch ${WORK_DIR}/missing.json --data generic:${WORK_DIR}/views --out ${WORK_DIR}/x)
run(2 ${CAMDEPTH} eval --model ${WORK_DIR}/run/model.safetensors --data generic:${WORK_DIR}/views --preset moon)
run(2 ${CAMDEPTH} synth --out ${WORK_DIR}/y --hfov 10,200)
run(2 ${CAMDEPTH} synth --out ${WORK_DIR}/y --room attic)
if(NOT last_output MATCHES "kitchen, living-room")
  message(FATAL_ERROR "--room attic did not list the kinds of room:\n${last_output}")
endif()
run(2 ${CAMDEPTH} synth --out ${WORK_DIR}/y --furnished 2)
run(2 ${CAMDEPTH} synth --out ${WORK_DIR}/y --furnished 1 --tabletop 0.5 --groceries 2)
run(2 ${CAMDEPTH} synth --out ${WORK_DIR}/y --furnished 1 --groceries 1)
run(2 ${TRAIN} --arch ${SOURCE_DIR}/models/arch/small.json --data "render:?furnished=-1" --out ${WORK_DIR}/x)
# A furnished room of a chosen kind through the camera asked for (Debian's furniture installed
# by tools/install-deps.sh).
if(EXISTS /usr/share/sweethome3d/furniture)
  run(0 ${CAMDEPTH} synth --out ${WORK_DIR}/kitchen --room kitchen --scenes 1 --views 1 --sizes 64x48
      --f 50,50 --spp 1 --close 1)
  file(GLOB kitchen_depth ${WORK_DIR}/kitchen/depth/*.png)
  if(NOT kitchen_depth)
    message(FATAL_ERROR "synth --room kitchen wrote no depth map")
  endif()
endif()
