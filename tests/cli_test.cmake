# Runs the camdepth command as a user would: a model, devices, a prediction on the sample image
# in both formats, and bad input that must fail with a message and a non-zero exit code.
file(REMOVE_RECURSE ${WORK_DIR})
file(MAKE_DIRECTORY ${WORK_DIR})

include(${CMAKE_CURRENT_LIST_DIR}/cli_common.cmake)

set(model ${WORK_DIR}/small.safetensors)
run(0 ${CAMDEPTH} model init --arch ${SOURCE_DIR}/models/arch/small.json --seed 3 --out ${model})
run(0 ${CAMDEPTH} model info ${model} --size 640x480)
if(NOT last_output MATCHES "FLOPs")
  message(FATAL_ERROR "model info printed no FLOPs:\n${last_output}")
endif()
# Importing weights: those of a model file under its own architecture, and refused (exit 3,
# naming the tensor) under another.
run(0 ${CAMDEPTH} model import ${model} --arch ${SOURCE_DIR}/models/arch/small.json
    --out ${WORK_DIR}/imported.safetensors --id imported)
run(0 ${CAMDEPTH} model info ${WORK_DIR}/imported.safetensors)
if(NOT last_output MATCHES "imported")
  message(FATAL_ERROR "the imported model lost its id:\n${last_output}")
endif()
# Without --arch a model file keeps its own architecture: a run's float32 model made a
# float16 file with a version, half the size.
run(0 ${CAMDEPTH} model import ${model} --out ${WORK_DIR}/own.safetensors --version v2 --f16)
run(0 ${CAMDEPTH} model info ${WORK_DIR}/own.safetensors)
if(NOT last_output MATCHES "model: +camdepth-small \\(version v2\\)")
  message(FATAL_ERROR "the model imported under its own architecture:\n${last_output}")
endif()
file(SIZE ${model} f32_size)
file(SIZE ${WORK_DIR}/own.safetensors f16_size)
math(EXPR most "${f32_size} * 55 / 100")
math(EXPR least "${f32_size} * 45 / 100")
if(f16_size GREATER most OR f16_size LESS least)
  message(FATAL_ERROR "--f16 wrote ${f16_size} bytes from ${f32_size}")
endif()
run(3 ${CAMDEPTH} model import ${model} --arch ${SOURCE_DIR}/models/arch/fastdepth.json
    --out ${WORK_DIR}/wrong.safetensors)
if(NOT last_output MATCHES "encoder.0.conv.weight")
  message(FATAL_ERROR "a wrong import names no tensor:\n${last_output}")
endif()
run(0 ${CAMDEPTH} devices)

set(image ${SOURCE_DIR}/tools/data/sample.png)
foreach(format exr png)
  run(0 ${CAMDEPTH} predict ${image} --f 500 --cx 320 --cy 240 --model ${model}
      --format ${format} --out ${WORK_DIR}/${format})
  foreach(map inverse_depth confidence normals)
    if(NOT EXISTS ${WORK_DIR}/${format}/${map}.${format})
      message(FATAL_ERROR "predict did not write ${map}.${format}")
    endif()
  endforeach()
  if(NOT EXISTS ${WORK_DIR}/${format}/preview.png)
    message(FATAL_ERROR "predict did not write preview.png")
  endif()
endforeach()

# Bad input: usage errors and invalid values exit 2, a broken model exits 3.
run(2 ${CAMDEPTH} predict ${image} --cx 320 --cy 240 --model ${model} --out ${WORK_DIR}/x)
run(2 ${CAMDEPTH} predict ${image} --f -4 --cx 320 --cy 240 --model ${model} --out ${WORK_DIR}/x)
run(2 ${CAMDEPTH} predict ${image} --f abc --cx 320 --cy 240 --model ${model} --out ${WORK_DIR}/x)
run(2 ${CAMDEPTH} predict ${image} --f nan --cx 320 --cy 240 --model ${model} --out ${WORK_DIR}/x)
file(WRITE ${WORK_DIR}/not-an-image.png "hello")
run(2 ${CAMDEPTH} predict ${WORK_DIR}/not-an-image.png --f 5 --cx 1 --cy 1 --model ${model} --out ${WORK_DIR}/x)
run(1 ${CAMDEPTH} predict ${WORK_DIR}/missing.png --f 5 --cx 1 --cy 1 --model ${model} --out ${WORK_DIR}/x)
file(WRITE ${WORK_DIR}/broken.safetensors "12345678garbage")
run(3 ${CAMDEPTH} predict ${image} --f 500 --cx 320 --cy 240 --model ${WORK_DIR}/broken.safetensors --out ${WORK_DIR}/x)
run(1 ${CAMDEPTH} predict ${image} --f 500 --cx 320 --cy 240 --device no-such-device-xyz --model ${model} --out ${WORK_DIR}/x)
run(2 ${CAMDEPTH} frobnicate)

# No OpenCL driver at all: the message says what to install.
file(MAKE_DIRECTORY ${WORK_DIR}/no-icds)
run(1 ${CMAKE_COMMAND} -E env OCL_ICD_VENDORS=${WORK_DIR}/no-icds ${CAMDEPTH} devices)
if(NOT last_output MATCHES "pocl-opencl-icd")
  message(FATAL_ERROR "no-platform error does not say what to install:\n${last_output}")
endif()
