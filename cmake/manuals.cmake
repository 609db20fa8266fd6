# camdepth_manuals(PROGRAM SECTION [INSTALL]): PROGRAM's man page and bash completion, written
# at build time by the program itself from the declaration it parses its command line with
# (cli/command_line.h), so that they cannot disagree with it. INSTALL installs both.
# (Leak checking off: sanitizer trees run this too, and LeakSanitizer's exit-time scan is not
# what this step is for.)
function(camdepth_manuals program section)
  set(dir ${CMAKE_BINARY_DIR}/manuals)
  set(page ${dir}/man${section}/${program}.${section})
  set(completion ${dir}/bash-completion/${program})
  add_custom_command(
    OUTPUT ${page} ${completion}
    COMMAND ${CMAKE_COMMAND} -E make_directory ${dir}/man${section} ${dir}/bash-completion
    COMMAND ${CMAKE_COMMAND} -E env ASAN_OPTIONS=detect_leaks=0 $<TARGET_FILE:${program}>
            --generate-man-page ${page}
    COMMAND ${CMAKE_COMMAND} -E env ASAN_OPTIONS=detect_leaks=0 $<TARGET_FILE:${program}>
            --generate-bash-completion ${completion}
    DEPENDS ${program}
    VERBATIM)
  add_custom_target(${program}_manuals ALL DEPENDS ${page} ${completion})
  if("INSTALL" IN_LIST ARGN)
    install(FILES ${page} DESTINATION ${CMAKE_INSTALL_MANDIR}/man${section})
    install(FILES ${completion} DESTINATION ${CMAKE_INSTALL_DATADIR}/bash-completion/completions)
  endif()
endfunction()
