# Benchmarks (Google Benchmark). Speed and memory targets live here, never in
# the tests. Run: build/release/bench/<name> (see docs/performance.md).
find_package(benchmark REQUIRED)

# rotahrs_bench(NAME SOURCES... LIBS lib...)
function(rotahrs_bench name)
  cmake_parse_arguments(B "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${B_SOURCES})
  target_link_libraries(${name} PRIVATE rotahrs_flags benchmark::benchmark ${B_LIBS})
endfunction()

rotahrs_bench(bench_estimator SOURCES bench_estimator.cpp LIBS rotahrs_sim rotahrs_estimator)
rotahrs_bench(bench_ipc SOURCES bench_ipc.cpp LIBS rotahrs_dds rotahrs_dds_loopback)
# BM_RotahrsdDds runs the daemon binary.
target_compile_definitions(bench_ipc PRIVATE ROTAHRSD_PATH="$<TARGET_FILE:rotahrsd>")
add_dependencies(bench_ipc rotahrsd)
rotahrs_bench(bench_daemon SOURCES bench_daemon.cpp LIBS rotahrs_daemon rotahrs_daemon_outputs)
