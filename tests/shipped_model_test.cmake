# The shipped model as users get it: `camdepth predict` runs it by default, and on rendered
# test views of cameras absent from its training it must be accurate, far better than the same
# architecture with random weights. The bounds sit well above the model card's numbers, so
# only a broken model or a broken engine fails them.
file(REMOVE_RECURSE ${WORK_DIR})
file(MAKE_DIRECTORY ${WORK_DIR})
include(${CMAKE_CURRENT_LIST_DIR}/cli_common.cmake)

run(0 ${CAMDEPTH} model info ${SHIPPED_MODEL})
string(REGEX MATCH "version [^)]*" shipped_version "${last_output}")
run(0 ${CAMDEPTH} predict ${SOURCE_DIR}/tools/data/sample.png --f 500 --cx 320 --cy 240
    --out ${WORK_DIR}/sample)
if(NOT shipped_version OR NOT last_output MATCHES "model ${SHIPPED_MODEL_ID} \\(${shipped_version}\\)")
  message(FATAL_ERROR "predict did not run the shipped model (${shipped_version}) by default:\n${last_output}")
endif()

set(test_set "synth:?seed=424242&scenes=6&views=1&sizes=352x288,208x368&hfov=45,95&pp=0.1&spp=1")
run(0 ${CAMDEPTH} model init --arch ${SHIPPED_ARCH} --seed 1
    --out ${WORK_DIR}/random.safetensors)
foreach(m shipped random)
  set(file ${SHIPPED_MODEL})
  if(m STREQUAL random)
    set(file ${WORK_DIR}/random.safetensors)
  endif()
  run(0 ${CAMDEPTH} eval --model ${file} --data ${test_set} --max-depth 20 --json ${WORK_DIR}/${m}.json)
  file(READ ${WORK_DIR}/${m}.json j)
  string(JSON ${m}_abs_rel GET "${j}" overall abs_rel)
  string(JSON ${m}_d1 GET "${j}" overall "delta_1.25")
endforeach()
message(STATUS "abs.rel shipped ${shipped_abs_rel}, random ${random_abs_rel}; "
               "delta<1.25 shipped ${shipped_d1}, random ${random_d1}")
if(shipped_abs_rel GREATER 0.5 OR shipped_d1 LESS 0.3)
  message(FATAL_ERROR "the shipped model is less accurate than its card says")
endif()
if(NOT shipped_abs_rel LESS random_abs_rel)
  message(FATAL_ERROR "the shipped model is no better than random weights")
endif()
