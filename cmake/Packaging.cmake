# Installation of the system files, the snapshot's C API for local consumers,
# the documentation, and the Debian package (CPack DEB). docs/packaging.md
# says what goes where and why.
#   cmake --build build/release --target package   ->  build/release/rotahrs_<version>_<arch>.deb

# The unit, /etc/rotahrs/rotahrsd.toml and the pkg-config file name absolute
# paths that depend on the install prefix: generated at install time
# (cmake/InstallSystemFiles.cmake.in), so ROTAHRS_LIBDIR comes first.
if(CMAKE_LIBRARY_ARCHITECTURE)
  set(ROTAHRS_LIBDIR lib/${CMAKE_LIBRARY_ARCHITECTURE})
else()
  set(ROTAHRS_LIBDIR ${CMAKE_INSTALL_LIBDIR})
endif()
configure_file(${PROJECT_SOURCE_DIR}/cmake/InstallSystemFiles.cmake.in
  ${PROJECT_BINARY_DIR}/InstallSystemFiles.cmake @ONLY)
install(SCRIPT ${PROJECT_BINARY_DIR}/InstallSystemFiles.cmake)
install(FILES ${PROJECT_SOURCE_DIR}/config/sim.toml ${PROJECT_SOURCE_DIR}/config/hardware.toml.template
  ${PROJECT_SOURCE_DIR}/config/cyclonedds-vehicle.xml.template ${PROJECT_SOURCE_DIR}/config/cyclonedds-loopback.xml
  DESTINATION ${CMAKE_INSTALL_DATADIR}/rotahrs/examples)

# The snapshot's C API (ipc/rotahrs_snapshot.h) and its reader, a static
# library (C++ inside, hence -lstdc++), with a pkg-config file:
#   cc client.c $(pkg-config --cflags --libs rotahrs-snapshot)
# The library and .pc file go to the multiarch directory (lib/x86_64-linux-gnu)
# whatever the prefix: Debian's linker and pkg-config search it under /usr
# and /usr/local alike, and a cross build finds the .pc of its architecture.
install(FILES ${PROJECT_SOURCE_DIR}/ipc/rotahrs_snapshot.h DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/rotahrs)
install(TARGETS rotahrs_snapshot ARCHIVE DESTINATION ${ROTAHRS_LIBDIR})
# The .pc file names the prefix: written at install time (InstallSystemFiles).

# Documentation, with the copyright file and the (gzip -9n) changelog Debian
# policy asks for in /usr/share/doc/<package>.
set(ROTAHRS_DOC_DIR ${CMAKE_INSTALL_DATADIR}/doc/rotahrs)
file(GLOB ROTAHRS_DOCS ${PROJECT_SOURCE_DIR}/docs/*.md)
install(FILES ${PROJECT_SOURCE_DIR}/README.md ${ROTAHRS_DOCS} DESTINATION ${ROTAHRS_DOC_DIR})
install(FILES ${PROJECT_SOURCE_DIR}/packaging/deb/copyright DESTINATION ${ROTAHRS_DOC_DIR})
# The example snapshot readers (examples/), where Debian keeps examples.
install(FILES ${PROJECT_SOURCE_DIR}/examples/snapshot_reader.c ${PROJECT_SOURCE_DIR}/examples/snapshot_reader.py
  DESTINATION ${ROTAHRS_DOC_DIR}/examples)
# Who answers for the package: the control file's Maintainer and the
# changelog's trailer. The default is a placeholder (RFC 2606 .invalid) until
# the project names a real address (docs/packaging.md, "Open points").
set(ROTAHRS_DEB_MAINTAINER "rotahrs developers <dev@rotahrs.invalid>" CACHE STRING
  "Maintainer of the Debian package: Name <address>")
configure_file(${PROJECT_SOURCE_DIR}/packaging/deb/changelog ${PROJECT_BINARY_DIR}/changelog @ONLY)
execute_process(COMMAND gzip -9nc ${PROJECT_BINARY_DIR}/changelog OUTPUT_FILE ${PROJECT_BINARY_DIR}/changelog.gz
  RESULT_VARIABLE gzip_rc)
if(NOT gzip_rc EQUAL 0)
  message(FATAL_ERROR "gzip -9n of packaging/deb/changelog failed: ${gzip_rc}")
endif()
install(FILES ${PROJECT_BINARY_DIR}/changelog.gz DESTINATION ${ROTAHRS_DOC_DIR})

# Manual pages (docs/man), gzip -9n as Debian policy 12.1 wants them.
foreach(page rotahrs.1 rotahrsd.8)
  configure_file(${PROJECT_SOURCE_DIR}/docs/man/${page} ${PROJECT_BINARY_DIR}/man/${page} COPYONLY)
  execute_process(COMMAND gzip -9nc ${PROJECT_BINARY_DIR}/man/${page} OUTPUT_FILE ${PROJECT_BINARY_DIR}/man/${page}.gz
    RESULT_VARIABLE gzip_rc)
  if(NOT gzip_rc EQUAL 0)
    message(FATAL_ERROR "gzip -9n of docs/man/${page} failed: ${gzip_rc}")
  endif()
  string(REGEX REPLACE ".*\\.([0-9])$" "\\1" section ${page})
  install(FILES ${PROJECT_BINARY_DIR}/man/${page}.gz DESTINATION ${CMAKE_INSTALL_MANDIR}/man${section})
endforeach()

# ---- the Debian package ----
find_program(DPKG_PROGRAM dpkg)
if(DPKG_PROGRAM)
  execute_process(COMMAND ${DPKG_PROGRAM} --print-architecture OUTPUT_VARIABLE ROTAHRS_DEB_ARCH
    OUTPUT_STRIP_TRAILING_WHITESPACE)
else()
  set(ROTAHRS_DEB_ARCH unknown)
endif()
# The changelog's latest entry must carry the package version (lintian checks it).
file(STRINGS ${PROJECT_SOURCE_DIR}/packaging/deb/changelog changelog_head LIMIT_COUNT 1)
if(NOT changelog_head MATCHES "^rotahrs \\(${PROJECT_VERSION}\\) ")
  message(FATAL_ERROR "packaging/deb/changelog: the first entry must be 'rotahrs (${PROJECT_VERSION}) ...' "
    "(project version ${PROJECT_VERSION}), got '${changelog_head}'")
endif()

set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME rotahrs)
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_PACKAGE_CONTACT "${ROTAHRS_DEB_MAINTAINER}")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "attitude and heading reference with a rotating MEMS IMU")
set(CPACK_PACKAGE_DESCRIPTION
  "rotahrs estimates the pitch, roll and heading of a small underwater vehicle
from a MEMS IMU on a two-axis rotation table, whose back-and-forth turns make
the gyro errors average out (Kang et al., Sensors 14(10):18075, 2014).
.
This package holds the daemon rotahrsd and its systemd unit (enabled, not
started), the rotahrs command-line tool (simulation studies, live view,
commands, replay), the shared-memory snapshot's C header and reader library
with a pkg-config file (rotahrs-snapshot), example configurations and the
simulation scenarios. The installed configuration runs the simulated rig;
every output says so (docs/packaging.md).")
set(CPACK_DEBIAN_FILE_NAME rotahrs_${PROJECT_VERSION}_${ROTAHRS_DEB_ARCH}.deb)
set(CPACK_DEBIAN_PACKAGE_SECTION science)
set(CPACK_DEBIAN_PACKAGE_PRIORITY optional)
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
# adduser: the postinst creates the system user and groups; init-system-helpers: deb-systemd-helper/-invoke.
set(CPACK_DEBIAN_PACKAGE_DEPENDS "adduser, init-system-helpers (>= 1.50)")
set(CPACK_DEBIAN_PACKAGE_CONTROL_STRICT_PERMISSION ON)
set(CPACK_DEBIAN_PACKAGE_CONTROL_EXTRA
  ${PROJECT_SOURCE_DIR}/packaging/deb/conffiles
  ${PROJECT_SOURCE_DIR}/packaging/deb/postinst
  ${PROJECT_SOURCE_DIR}/packaging/deb/prerm
  ${PROJECT_SOURCE_DIR}/packaging/deb/postrm)
set(CPACK_STRIP_FILES ON)
# Where the test (tests/packaging) finds the package.
set(ROTAHRS_DEB_FILE ${PROJECT_BINARY_DIR}/${CPACK_DEBIAN_FILE_NAME})
include(CPack)
