# Shared-memory snapshot and DDS outputs. Cross-process cases spawn small
# helper executables (never fork a threaded test process).
add_executable(snapshot_peer snapshot_peer.cpp)
target_link_libraries(snapshot_peer PRIVATE rotahrs_snapshot)

# The C API from plain C: its own library, so C gets C warnings only.
add_library(rotahrs_test_snapshot_c STATIC test_snapshot_c.c)
target_include_directories(rotahrs_test_snapshot_c PRIVATE ${PROJECT_SOURCE_DIR})
set_target_properties(rotahrs_test_snapshot_c PROPERTIES C_STANDARD 11 C_STANDARD_REQUIRED ON)
target_compile_options(rotahrs_test_snapshot_c PRIVATE -Wall -Wextra -Wpedantic -Wconversion
  $<$<BOOL:${ROTAHRS_WERROR}>:-Werror> $<$<BOOL:${ROTAHRS_SANITIZE}>:-fsanitize=address,undefined>)

rotahrs_test(test_snapshot SOURCES test_snapshot.cpp
  LIBS rotahrs_snapshot rotahrs_test_snapshot_c LABELS ipc)
target_compile_definitions(test_snapshot PRIVATE ROTAHRS_SNAPSHOT_PEER="$<TARGET_FILE:snapshot_peer>")
add_dependencies(test_snapshot snapshot_peer)

rotahrs_test(test_commands SOURCES test_commands.cpp LIBS rotahrs_dds LABELS ipc)

add_executable(dds_peer dds_peer.cpp)
target_link_libraries(dds_peer PRIVATE rotahrs_dds)
rotahrs_test(test_dds SOURCES test_dds.cpp LIBS rotahrs_dds LABELS ipc)
target_compile_definitions(test_dds PRIVATE ROTAHRS_DDS_PEER="$<TARGET_FILE:dds_peer>")
add_dependencies(test_dds dds_peer)

# The header's flag definitions and the docs' tables against the lists.
rotahrs_test(test_snapshot_contract SOURCES test_snapshot_contract.cpp LIBS rotahrs_snapshot LABELS ipc)
target_compile_definitions(test_snapshot_contract PRIVATE ROTAHRS_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# The compile-time contract checks must reject each kind of drift (and accept none).
set(drift_regex_1 "M_EXTRA.+not handled in switch")
set(drift_regex_2 "must have exactly the enumerators of ROTAHRS_STATE_LIST")
set(drift_regex_3 "T_D.+not handled in switch")
set(drift_regex_4 "must pair up enumerator by enumerator")
foreach(drift 0 1 2 3 4)
  add_test(NAME ipc_contract_drift_${drift}
    COMMAND ${CMAKE_CXX_COMPILER} -std=c++20 -fsyntax-only -I${PROJECT_SOURCE_DIR} -DROTAHRS_DRIFT=${drift}
      ${CMAKE_CURRENT_SOURCE_DIR}/contract_drift.cpp)
  if(drift EQUAL 0)
    set_tests_properties(ipc_contract_drift_${drift} PROPERTIES LABELS ipc)
  else()
    set_tests_properties(ipc_contract_drift_${drift} PROPERTIES LABELS ipc
      PASS_REGULAR_EXPRESSION "${drift_regex_${drift}}")
  endif()
endforeach()
