# Deployment: the systemd unit, its example config, the service user, and the .deb (CPack).
set(CAMDEPTH_CONFIG_DIR ${CMAKE_INSTALL_FULL_SYSCONFDIR}/camdepth)
set(CAMDEPTH_INSTALLED_MODEL ${CMAKE_INSTALL_FULL_DATADIR}/camdepth/models/${CAMDEPTH_SHIPPED_MODEL_FILE})
configure_file(camdepthd.service.in ${CMAKE_CURRENT_BINARY_DIR}/camdepthd.service @ONLY)
# The example config is what camdepthd prints for the installed paths: every key with its
# help and default, from the one table of keys (server/config.cpp). (Leak checking off: an ASan
# tree runs this too, and LeakSanitizer's exit-time scan is not what this step is for.)
set(CAMDEPTH_CONF ${CMAKE_CURRENT_BINARY_DIR}/camdepthd.conf)
add_custom_command(
  OUTPUT ${CAMDEPTH_CONF}
  COMMAND ${CMAKE_COMMAND} -E env ASAN_OPTIONS=detect_leaks=0 $<TARGET_FILE:camdepthd>
          --model ${CAMDEPTH_INSTALLED_MODEL} --cache-dir /var/cache/camdepth --print-config
          > ${CAMDEPTH_CONF}
  DEPENDS camdepthd)
add_custom_target(camdepthd_conf ALL DEPENDS ${CAMDEPTH_CONF})

camdepth_manuals(camdepth 1 INSTALL)
camdepth_manuals(camdepth-client 1 INSTALL)
camdepth_manuals(camdepthd 8 INSTALL)

install(FILES ${CMAKE_CURRENT_BINARY_DIR}/camdepthd.service
        DESTINATION ${CMAKE_INSTALL_PREFIX}/lib/systemd/system)
install(FILES camdepth.sysusers DESTINATION ${CMAKE_INSTALL_PREFIX}/lib/sysusers.d
        RENAME camdepth.conf)
install(FILES ${CAMDEPTH_CONF} DESTINATION ${CAMDEPTH_CONFIG_DIR})
install(FILES ${CAMDEPTH_SHIPPED_MODEL} ${CMAKE_SOURCE_DIR}/models/README.md
        DESTINATION ${CMAKE_INSTALL_DATADIR}/camdepth/models)
install(FILES ${CMAKE_SOURCE_DIR}/proto/openapi.yaml DESTINATION ${CMAKE_INSTALL_DATADIR}/camdepth)
install(FILES ${CMAKE_SOURCE_DIR}/README.md DESTINATION ${CMAKE_INSTALL_DOCDIR})

# cpack -G DEB in a build tree configured with -DCMAKE_INSTALL_PREFIX=/usr (tools/make-deb.sh).
set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME camdepth)
set(CPACK_PACKAGE_CONTACT "camdepth developers <camdepth@localhost>")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "camera-aware single-view depth service (camdepthd)")
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_SECTION science)
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
set(CPACK_DEBIAN_PACKAGE_DEPENDS "pocl-opencl-icd | opencl-icd, adduser")
set(CPACK_DEBIAN_PACKAGE_CONTROL_EXTRA
    ${CMAKE_CURRENT_SOURCE_DIR}/postinst ${CMAKE_CURRENT_SOURCE_DIR}/prerm
    ${CMAKE_CURRENT_SOURCE_DIR}/conffiles)
set(CPACK_DEBIAN_PACKAGE_CONTROL_STRICT_PERMISSION ON)
include(CPack)
