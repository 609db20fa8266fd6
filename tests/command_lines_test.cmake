# The four programs' command lines as a new user tries them: every command and subcommand answers
# --help and --version with exit code 0, refuses an unknown flag by name with exit code 2, shares
# flag names where the meaning is shared, and has a man page (without roff warnings) and a bash
# completion built from the same declaration.
# -DCAMDEPTH=... -DCLIENT=... -DDAEMON=... [-DTRAIN=...] -DMANUALS=DIR
include(${CMAKE_CURRENT_LIST_DIR}/cli_common.cmake)

# program|section|commands (";"-free: "," between commands, "/" between a group and its own)
set(programs "${CAMDEPTH}|1|devices,predict,model/init,model/import,model/info,synth,eval,consistency,compare,depth-stats,plot-training"
             "${CLIENT}|1|predict,health,model,stream"
             "${DAEMON}|8|")
if(TRAIN)
  list(APPEND programs "${TRAIN}|1|")
endif()

function(expect_in text what where)
  string(FIND "${text}" "${what}" at)
  if(at EQUAL -1)
    message(FATAL_ERROR "${where} does not say '${what}':\n${text}")
  endif()
endfunction()

foreach(entry IN LISTS programs)
  string(REPLACE "|" ";" fields "${entry}")
  list(GET fields 0 exe)
  list(GET fields 1 section)
  list(LENGTH fields n)
  set(commands "")
  if(n GREATER 2)
    list(GET fields 2 commands)
    string(REPLACE "," ";" commands "${commands}")
  endif()
  get_filename_component(name ${exe} NAME)

  run(0 ${exe} --help)
  expect_in("${last_output}" "Usage: ${name}" "${name} --help")
  run(0 ${exe} --version)
  expect_in("${last_output}" "${name} ${VERSION}" "${name} --version")
  run(2 ${exe} --no-such-flag)
  expect_in("${last_output}" "--no-such-flag" "${name} --no-such-flag")

  set(page ${MANUALS}/man${section}/${name}.${section})
  if(NOT EXISTS ${page})
    message(FATAL_ERROR "no man page ${page}")
  endif()
  execute_process(COMMAND groff -man -Tutf8 -ww -z ${page} RESULT_VARIABLE rc ERROR_VARIABLE warnings)
  if(NOT rc EQUAL 0 OR NOT warnings STREQUAL "")
    message(FATAL_ERROR "groff warns about ${page}:\n${warnings}")
  endif()
  file(READ ${page} man_text)
  set(completion ${MANUALS}/bash-completion/${name})
  run(0 bash -n ${completion})

  foreach(command IN LISTS commands)
    string(REPLACE "/" ";" words "${command}")
    string(REPLACE "/" " " spaced "${command}")
    run(0 ${exe} ${words} --help)
    expect_in("${last_output}" "Usage: ${name} ${spaced}" "${name} ${spaced} --help")
    run(2 ${exe} ${words} --no-such-flag)
    expect_in("${last_output}" "--no-such-flag" "${name} ${spaced} --no-such-flag")
    string(REPLACE "-" "\\-" roff "${name} ${spaced}")  # roff's hyphen
    expect_in("${man_text}" ".SS \"${roff}\"" "${page}")
  endforeach()
endforeach()

# The same meaning, the same flag.
run(0 ${CAMDEPTH} predict --help)
set(predict_help "${last_output}")
run(0 ${DAEMON} --help)
set(daemon_help "${last_output}")
run(0 ${CLIENT} predict --help)
set(client_help "${last_output}")
foreach(flag --model --cache-dir --longest-side)
  expect_in("${predict_help}" "${flag} " "camdepth predict --help")
  expect_in("${daemon_help}" "${flag} " "camdepthd --help")
endforeach()
foreach(flag --f --fx --fy --cx --cy --out --format --outputs)
  expect_in("${predict_help}" "${flag} " "camdepth predict --help")
  expect_in("${client_help}" "${flag} " "camdepth-client predict --help")
endforeach()
expect_in("${daemon_help}" "--token-file " "camdepthd --help")
expect_in("${client_help}" "--token-file " "camdepth-client predict --help")

# The completion, as bash runs it when TAB is pressed after "camdepth pre".
get_filename_component(camdepth_name ${CAMDEPTH} NAME)
# (Lines, not semicolons: a semicolon would split the CMake list run() passes on.)
set(script [=[
source "$1"
COMP_WORDS=(camdepth pre)
COMP_CWORD=1
_camdepth
echo "${COMPREPLY[*]}"
]=])
run(0 bash -c "${script}" bash ${MANUALS}/bash-completion/${camdepth_name})
if(NOT last_output STREQUAL "predict\n")
  message(FATAL_ERROR "completing 'camdepth pre' gave '${last_output}'")
endif()
