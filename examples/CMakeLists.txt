# Small clients of the snapshot, as a user writes them: the C one against
# the public header as the package installs it (<rotahrs/rotahrs_snapshot.h>)
# and the reader library; the Python one from docs/snapshot-layout.md alone.
# Both are run against a live rotahrsd by test_rotahrsd (ExampleReaders).
configure_file(${PROJECT_SOURCE_DIR}/ipc/rotahrs_snapshot.h ${CMAKE_CURRENT_BINARY_DIR}/include/rotahrs/rotahrs_snapshot.h
               COPYONLY)
add_executable(snapshot_reader_example snapshot_reader.c)
set_target_properties(snapshot_reader_example PROPERTIES C_STANDARD 11 C_STANDARD_REQUIRED ON C_EXTENSIONS OFF)
target_include_directories(snapshot_reader_example PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/include)
target_link_libraries(snapshot_reader_example PRIVATE rotahrs_snapshot)
