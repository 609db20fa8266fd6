# The experiment scripts in their tiny configurations, from scratch: Table 5 end to end, the
# recipes of camdepth-small and of the shipped model, each checked for what it must write.
file(REMOVE_RECURSE ${WORK_DIR})
file(MAKE_DIRECTORY ${WORK_DIR})
include(${CMAKE_CURRENT_LIST_DIR}/cli_common.cmake)
set(ENV{CAMDEPTH_BIN} ${BIN_DIR})

run(0 ${SOURCE_DIR}/tools/experiments/table5.sh ${WORK_DIR}/table5 --tiny --jobs 2)
file(STRINGS ${WORK_DIR}/table5/table5.md rows ENCODING UTF-8 REGEX "^\\| s[0-9][^|]*\\| \\(")
file(STRINGS ${WORK_DIR}/table5/table5.md paired ENCODING UTF-8 REGEX "^\\| s[0-9][^|]*\\| -?[0-9.]+ ± [0-9.]+ \\| -?[0-9.]+ ± [0-9.]+ \\|$")
list(LENGTH paired n_paired)
if(NOT n_paired EQUAL 4)
  message(FATAL_ERROR "table5.md has ${n_paired} paired-difference rows, expected 4")
endif()
list(LENGTH rows n_rows)
if(NOT n_rows EQUAL 24)
  message(FATAL_ERROR "table5.md has ${n_rows} result rows, expected 6 networks x 4 tests")
endif()
foreach(row ${rows})
  if(row MATCHES "null" OR NOT row MATCHES "\\| [0-9.]+ \\| [0-9.]+ \\|$")
    message(FATAL_ERROR "table5.md row without numbers: ${row}")
  endif()
endforeach()
file(READ ${WORK_DIR}/table5/consistency.md consistency)
string(REGEX MATCHALL "Spread of the median ratio" spreads "${consistency}")
list(LENGTH spreads n_spreads)
if(NOT n_spreads EQUAL 2)
  message(FATAL_ERROR "consistency.md has ${n_spreads} spreads, expected 2:\n${consistency}")
endif()
# Run again: everything is done, so nothing is redone and the report is rewritten as before.
file(READ ${WORK_DIR}/table5/table5.md first)
run(0 ${SOURCE_DIR}/tools/experiments/table5.sh ${WORK_DIR}/table5 --tiny)
file(READ ${WORK_DIR}/table5/table5.md second)
if(NOT first STREQUAL second)
  message(FATAL_ERROR "re-running a finished experiment changed its table")
endif()
run(2 ${SOURCE_DIR}/tools/experiments/table5.sh ${WORK_DIR}/x --huge)

# A model recipe in its tiny configuration, and the model and card metrics it must leave.
function(run_recipe script dir)
  run(0 ${SOURCE_DIR}/tools/experiments/${script} ${dir} --tiny)
  foreach(f final.safetensors test.json consistency.json)
    if(NOT EXISTS ${dir}/${f})
      message(FATAL_ERROR "${script} wrote no ${f}")
    endif()
  endforeach()
endfunction()

run_recipe(small_model.sh ${WORK_DIR}/small)

# The real-camera recipe and table, where the shared pretrained files and real frames are.
if(DEFINED ENV{CAMDEPTH_SHARED_DIR})
  set(shared $ENV{CAMDEPTH_SHARED_DIR})
else()
  set(shared ${SOURCE_DIR}/../shared)
endif()
if(NOT EXISTS ${shared}/pretrained/fastdepth_nyu.safetensors OR NOT EXISTS ${shared}/data/real)
  message(STATUS "skipped the real-camera experiments: no ${shared}/pretrained or data/real")
  return()
endif()
# The shipped model's recipe is the long run's: three parts (one step of each of its mixes)
# that make one run of three steps, and a step to stop at that the run has passed is refused.
run_recipe(shipped_model.sh ${WORK_DIR}/long)
run(0 ${BIN_DIR}/camdepth model info ${WORK_DIR}/long/final.safetensors)
if(NOT last_output MATCHES "model: +camdepth-fastdepth-unet \\(version long-3\\)")
  message(FATAL_ERROR "the shipped-model recipe's model lacks its id or version:\n${last_output}")
endif()
file(STRINGS ${WORK_DIR}/long/renders/log.jsonl steps REGEX "\"loss\"")
list(LENGTH steps n_steps)
if(NOT n_steps EQUAL 3)
  message(FATAL_ERROR "the long run's three parts logged ${n_steps} steps, expected 3")
endif()
run(2 ${SOURCE_DIR}/tools/experiments/long_model.sh ${WORK_DIR}/long --tiny --until 2)
if(NOT last_output MATCHES "at step 3, past --until 2")
  message(FATAL_ERROR "long_model.sh went back to an earlier step:\n${last_output}")
endif()
run(0 ${SOURCE_DIR}/tools/experiments/real_camera_model.sh ${WORK_DIR}/real --tiny)
# The long run's options: renders only, shelf views in furnished rooms, the weights averaged,
# the cameras' field of view narrowed.
run(0 ${SOURCE_DIR}/tools/experiments/real_camera_model.sh ${WORK_DIR}/real-average --tiny
    --renders-only --furnished 0.5 --shelf 0.5 --average 0.9 --hfov 25,90)
if(NOT EXISTS ${WORK_DIR}/real-average/average.safetensors
   OR NOT EXISTS ${WORK_DIR}/real-average/model.safetensors)
  message(FATAL_ERROR "real_camera_model.sh --average left no weight average in its run")
endif()
# --hfov reaches the renderer's spec: a field of view it refuses stops the run.
run(2 ${SOURCE_DIR}/tools/experiments/real_camera_model.sh ${WORK_DIR}/wide --tiny --renders-only
    --hfov 40,200)
if(NOT last_output MATCHES "hfov=40,200[^\n]*hfov must be below 179 degrees")
  message(FATAL_ERROR "real_camera_model.sh --hfov did not reach the renders:\n${last_output}")
endif()
# --groceries reaches the renders' spec: without table-top views it is refused.
run(2 ${SOURCE_DIR}/tools/experiments/real_camera_model.sh ${WORK_DIR}/groceries --tiny
    --renders-only --furnished 0.5 --groceries 1)
if(NOT last_output MATCHES "groceries=1[^\n]*groceries stand on the cluttered tops")
  message(FATAL_ERROR "real_camera_model.sh --groceries did not reach the renders:\n${last_output}")
endif()
# --focal-normalization reaches the trained architecture.
run(0 ${SOURCE_DIR}/tools/experiments/real_camera_model.sh ${WORK_DIR}/focal200 --tiny
    --renders-only --focal-normalization 200)
run(0 ${BIN_DIR}/camdepth model info ${WORK_DIR}/focal200/model.safetensors)
if(NOT last_output MATCHES "\"focal_normalization\": 200")
  message(FATAL_ERROR "real_camera_model.sh --focal-normalization did not reach the model:\n${last_output}")
endif()
# A fine-tune: a trained model (here under an id of its own) taught the canonical camera; its
# id and weights carry over, and a focal length of zero is refused.
run(0 ${BIN_DIR}/camdepth model import ${WORK_DIR}/real/model.safetensors
    --arch ${SOURCE_DIR}/models/arch/fastdepth-unet.json --id finetune-source
    --out ${WORK_DIR}/finetune-source.safetensors)
run(0 ${SOURCE_DIR}/tools/experiments/real_camera_model.sh ${WORK_DIR}/finetune --tiny
    --renders-only --init-model ${WORK_DIR}/finetune-source.safetensors --focal-normalization 200
    --lr 1e-4)
run(0 ${BIN_DIR}/camdepth model info ${WORK_DIR}/finetune/model.safetensors)
if(NOT last_output MATCHES "model: +finetune-source \\(version step-3\\)"
   OR NOT last_output MATCHES "\"focal_normalization\": 200")
  message(FATAL_ERROR "the fine-tune did not start from --init-model with --focal-normalization:\n${last_output}")
endif()
run(2 ${SOURCE_DIR}/tools/experiments/real_camera_model.sh ${WORK_DIR}/finetune-zero --tiny
    --renders-only --init-model ${WORK_DIR}/finetune-source.safetensors --focal-normalization 0)
if(NOT last_output MATCHES "focal-normalization is a focal length")
  message(FATAL_ERROR "a focal normalization of 0 was not refused:\n${last_output}")
endif()
# --depth-loss reaches the trainer: a fine-tune with the log term runs, an unknown term stops it.
run(0 ${SOURCE_DIR}/tools/experiments/real_camera_model.sh ${WORK_DIR}/finetune-log --tiny
    --renders-only --init-model ${WORK_DIR}/finetune-source.safetensors --depth-loss log --lr 1e-4)
run(2 ${SOURCE_DIR}/tools/experiments/real_camera_model.sh ${WORK_DIR}/finetune-cubic --tiny
    --renders-only --init-model ${WORK_DIR}/finetune-source.safetensors --depth-loss cubic)
if(NOT last_output MATCHES "--depth-loss is inverse or log")
  message(FATAL_ERROR "an unknown --depth-loss was not refused:\n${last_output}")
endif()
# --input-colour and --standardize-input reach the fine-tuned architecture.
run(0 ${SOURCE_DIR}/tools/experiments/real_camera_model.sh ${WORK_DIR}/finetune-luma --tiny
    --renders-only --init-model ${WORK_DIR}/finetune-source.safetensors --input-colour luma
    --standardize-input 0.45,0.22 --lr 1e-4)
run(0 ${BIN_DIR}/camdepth model info ${WORK_DIR}/finetune-luma/model.safetensors)
if(NOT last_output MATCHES "\"colour\": \"luma\"" OR NOT last_output MATCHES "\"std\": 0.21")
  message(FATAL_ERROR "real_camera_model.sh's input readings did not reach the model:\n${last_output}")
endif()
# A fine-tune with FastDepth's own encoder, kept fixed: the encoder leaves it bit for bit as
# FastDepth's file has it while the decoder moves off the model it started from;
# --pretrained-encoder without a model to start from is refused.
run(0 ${SOURCE_DIR}/tools/experiments/real_camera_model.sh ${WORK_DIR}/frozen --tiny
    --renders-only --init-model ${WORK_DIR}/finetune-source.safetensors --pretrained-encoder
    --freeze-encoder --lr 1e-3)
file(WRITE ${WORK_DIR}/check_frozen.py "import sys
sys.path.insert(0, '${SOURCE_DIR}/tools/experiments')
import blend_models as m
_, fastdepth = m.read('${shared}/pretrained/fastdepth_nyu.safetensors')
_, start = m.read('${WORK_DIR}/finetune-source.safetensors')
_, tuned = m.read('${WORK_DIR}/frozen/model.safetensors')
encoder = [k for k in tuned if k.startswith('encoder.')]
assert encoder and all(tuned[k][1] == fastdepth[k][1] for k in encoder), 'the encoder moved'
moved = max(abs(x - y) for k in tuned if k.startswith('decoder.') for x, y in zip(tuned[k][1], start[k][1]))
assert moved > 1e-6, moved
")
run(0 python3 ${WORK_DIR}/check_frozen.py)
run(2 ${SOURCE_DIR}/tools/experiments/real_camera_model.sh ${WORK_DIR}/frozen-fresh --tiny
    --renders-only --pretrained-encoder)
if(NOT last_output MATCHES "--pretrained-encoder needs --init-model")
  message(FATAL_ERROR "--pretrained-encoder without --init-model was not refused:\n${last_output}")
endif()
# The photometric probe scores a model on every real source with one change to the images'
# look; an unknown change is refused before anything is written.
run(0 ${SOURCE_DIR}/tools/experiments/photometric_probe.sh ${WORK_DIR}/real/model.safetensors
    ${WORK_DIR}/probe --changes desat)
if(NOT last_output MATCHES "\\| desat \\(`-modulate 100,40`\\) \\| [0-9.]+ \\| [0-9.]+ \\| [0-9.]+ \\| [0-9.]+ \\|")
  message(FATAL_ERROR "the photometric probe gave no row of four scores:\n${last_output}")
endif()
run(2 ${SOURCE_DIR}/tools/experiments/photometric_probe.sh ${WORK_DIR}/real/model.safetensors
    ${WORK_DIR}/probe --changes sepia)
# The fine-tune with one real office sequence: it trains and validates the held-out sources.
run(0 ${SOURCE_DIR}/tools/experiments/sun3d_finetune.sh ${WORK_DIR}/sun3d-frag1 --tiny)
if(NOT last_output MATCHES "realsense-d4xx [0-9.]+ realsense-f200 [0-9.]+ sun3d-fragment-2 [0-9.]+\n")
  message(FATAL_ERROR "the SUN3D fine-tune did not validate its held-out sources:\n${last_output}")
endif()
run(2 ${SOURCE_DIR}/tools/experiments/sun3d_finetune.sh ${WORK_DIR}/sun3d-frag1 --huge)
run(0 ${SOURCE_DIR}/tools/experiments/sun3d_finetune.sh ${WORK_DIR}/sun3d-frag2 --fragment 2 --tiny)
if(NOT last_output MATCHES "realsense-d4xx [0-9.]+ realsense-f200 [0-9.]+ sun3d-fragment-1 [0-9.]+\n")
  message(FATAL_ERROR "the swapped SUN3D fine-tune did not hold out fragment 1:\n${last_output}")
endif()
run(2 ${SOURCE_DIR}/tools/experiments/sun3d_finetune.sh ${WORK_DIR}/sun3d-frag3 --fragment 3 --tiny)
# With FastDepth's encoder as a teacher, the log has the teacher's term at every step.
run(0 ${SOURCE_DIR}/tools/experiments/real_camera_model.sh ${WORK_DIR}/teacher --tiny --renders-only
    --init-model ${WORK_DIR}/real/model.safetensors --teacher 10)
file(STRINGS ${WORK_DIR}/teacher/log.jsonl taught REGEX "\"teacher\":[0-9]")
list(LENGTH taught n_taught)
if(NOT n_taught EQUAL 3)
  message(FATAL_ERROR "the teacher's run logged its term at ${n_taught} of 3 steps")
endif()
# The F200 fine-tune trains on the F200 alone and validates the other three sources.
run(0 ${SOURCE_DIR}/tools/experiments/real_camera_model.sh ${WORK_DIR}/f200 --tiny --f200
    --init-model ${WORK_DIR}/real/model.safetensors)
if(NOT last_output MATCHES "realsense-d4xx [0-9.]+ sun3d-fragment-1 [0-9.]+ sun3d-fragment-2 [0-9.]+\n")
  message(FATAL_ERROR "the F200 fine-tune did not validate the other sources:\n${last_output}")
endif()
run(2 ${SOURCE_DIR}/tools/experiments/real_camera_model.sh ${WORK_DIR}/f200-only --tiny --f200
    --renders-only)
# The scale-stretch diagnostic: a row of scores for each of the four sources, fitted without it.
set(stretch ${SOURCE_DIR}/tools/experiments/real_scale_stretch.py)
run(0 ${stretch} ${SOURCE_DIR}/models/camdepth-fastdepth-unet.safetensors ${WORK_DIR}/stretch --limit 2)
string(REGEX MATCHALL "\n\\| [a-z0-9_-]+ \\| 2 \\| [0-9.]+ \\| [0-9.]+ \\| [0-9.]+ \\| [0-9.]+ \\| -?[0-9.]+, -?[0-9.]+ \\|"
       stretch_rows "${last_output}")
list(LENGTH stretch_rows n_stretch_rows)
if(NOT n_stretch_rows EQUAL 4)
  message(FATAL_ERROR "the stretch diagnostic gave ${n_stretch_rows} rows, expected 4:\n${last_output}")
endif()
run(2 ${stretch} ${WORK_DIR}/real/model.safetensors ${WORK_DIR}/stretch --limit 0)
run(2 ${stretch} ${WORK_DIR}/real/model.safetensors ${WORK_DIR}/stretch --size 3)
# A blend of two models is (1 - t) A + t B, tensor by tensor; models of other architectures are
# refused.
set(blend ${SOURCE_DIR}/tools/experiments/blend_models.py)
run(0 ${BIN_DIR}/camdepth model init --arch ${SOURCE_DIR}/models/arch/fastdepth-unet.json --seed 5
    --f16 --out ${WORK_DIR}/random.safetensors)
run(0 ${blend} ${WORK_DIR}/real/model.safetensors ${WORK_DIR}/random.safetensors 0.25
    ${WORK_DIR}/blend.safetensors)
file(WRITE ${WORK_DIR}/check_blend.py "import sys
sys.path.insert(0, '${SOURCE_DIR}/tools/experiments')
import blend_models as m
_, a = m.read('${WORK_DIR}/real/model.safetensors')
_, b = m.read('${WORK_DIR}/random.safetensors')
_, c = m.read('${WORK_DIR}/blend.safetensors')
assert a.keys() == c.keys()
worst = max(abs(z - (0.75 * x + 0.25 * y)) / (1 + abs(z)) for k in a for x, y, z in zip(a[k][1], b[k][1], c[k][1]))
moved = max(abs(x - y) for k in a for x, y in zip(a[k][1], b[k][1]))
assert moved > 1e-4 and worst < 1e-6, (moved, worst)
")
run(0 python3 ${WORK_DIR}/check_blend.py)
run(0 ${BIN_DIR}/camdepth model info ${WORK_DIR}/blend.safetensors)
run(2 ${blend} ${WORK_DIR}/real/model.safetensors ${WORK_DIR}/focal200/model.safetensors 0.5
    ${WORK_DIR}/blend-other.safetensors)
if(NOT last_output MATCHES "different architectures")
  message(FATAL_ERROR "models of two architectures were blended:\n${last_output}")
endif()
# Kept in the repository and restored on a fresh machine, the run resumes at its last step.
set(keep ${SOURCE_DIR}/tools/experiments/keep_run.py)
run(0 ${keep} save ${WORK_DIR}/real-average ${WORK_DIR}/kept)
run(0 ${keep} restore ${WORK_DIR}/kept ${WORK_DIR}/restored)
run(0 ${SOURCE_DIR}/tools/experiments/real_camera_model.sh ${WORK_DIR}/restored --tiny
    --renders-only --furnished 0.5 --shelf 0.5 --average 0.9 --hfov 25,90)
if(NOT last_output MATCHES "resuming [^\n]*restored at step 3")
  message(FATAL_ERROR "the restored run did not resume at its step:\n${last_output}")
endif()
run(0 ${CMAKE_COMMAND} -E compare_files ${WORK_DIR}/real-average/model.safetensors
    ${WORK_DIR}/restored/model.safetensors)
file(REMOVE ${WORK_DIR}/kept/optimizer-3.pt)
run(2 ${keep} save ${WORK_DIR}/kept ${WORK_DIR}/kept-again)
run(2 ${keep} save ${WORK_DIR}/no-such-run ${WORK_DIR}/kept-again)
run(0 ${BIN_DIR}/camdepth model import ${shared}/pretrained/fastdepth_nyu.safetensors
    --arch ${SOURCE_DIR}/models/arch/fastdepth.json --out ${WORK_DIR}/fastdepth-nyu.safetensors)
run(2 ${BIN_DIR}/camdepth model import ${shared}/pretrained/fastdepth_nyu.safetensors
    --out ${WORK_DIR}/no-arch.safetensors)
if(NOT last_output MATCHES "has no architecture of its own")
  message(FATAL_ERROR "weights without an architecture were imported:\n${last_output}")
endif()
run(0 ${SOURCE_DIR}/tools/experiments/real_cameras.sh ${WORK_DIR}/table ${WORK_DIR}/real/model.safetensors
    ${WORK_DIR}/fastdepth-nyu.safetensors --tiny)
file(STRINGS ${WORK_DIR}/table/real_cameras.md rows ENCODING UTF-8 REGEX "^\\| [a-z0-9-]+ \\| 2 \\|")
list(LENGTH rows n_rows)
if(NOT n_rows EQUAL 16)
  message(FATAL_ERROR "real_cameras.md has ${n_rows} rows, expected 4 sources x (2 models + 2 floors)")
endif()
run(0 ${SOURCE_DIR}/tools/experiments/focal_response.sh ${WORK_DIR}/focal
    ${WORK_DIR}/real/model.safetensors --tiny)
file(STRINGS ${WORK_DIR}/focal/focal_response.md exponents ENCODING UTF-8
     REGEX "^\\| model \\| [a-z0-9-]+ \\| [0-9.]+ \\| [0-9.]+ \\| [0-9.]+ \\| -?[0-9.]+ \\|$")
set(cell "[0-9.]+ \\([0-9.]+\\)")  # abs.rel (sc.inv); CMake's regex has no {n}
file(STRINGS ${WORK_DIR}/focal/focal_response.md bands ENCODING UTF-8
     REGEX "^\\| model \\| [a-z -]+ views \\| ${cell} \\| ${cell} \\| ${cell} \\| ${cell} \\|$")
list(LENGTH exponents n_exponents)
list(LENGTH bands n_bands)
if(NOT n_exponents EQUAL 3 OR NOT n_bands EQUAL 3)
  message(FATAL_ERROR "focal_response.md has ${n_exponents} exponent and ${n_bands} field-of-view "
                      "rows, expected 3 real sources and 3 kinds of view")
endif()
