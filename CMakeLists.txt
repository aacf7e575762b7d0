cmake_minimum_required(VERSION 3.25)
project(rotahrs VERSION 0.1.0 LANGUAGES C CXX)

# Release unless told otherwise: the physics studies and benchmarks are meant
# to be run optimised.
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(ROTAHRS_WERROR "Treat build warnings as errors" OFF)
option(ROTAHRS_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(ROTAHRS_BUILD_TESTS "Build the test suite" ON)
option(ROTAHRS_BUILD_BENCH "Build the benchmarks" ON)

include(cmake/Warnings.cmake)
include(GNUInstallDirs)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(Boost 1.74 REQUIRED)
find_package(Threads REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(TOMLPP REQUIRED IMPORTED_TARGET tomlplusplus)

# Every folder is one layer of the architecture; see README.md.
add_subdirectory(core)
add_subdirectory(estimator)
add_subdirectory(motor)
add_subdirectory(sensors)
add_subdirectory(record)
add_subdirectory(storage)
add_subdirectory(sim)
add_subdirectory(idl)
add_subdirectory(ipc)
add_subdirectory(daemon)
add_subdirectory(tools)
add_subdirectory(examples)

# Install rules beyond the binaries, and the Debian package (docs/packaging.md).
include(cmake/Packaging.cmake)

if(ROTAHRS_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(ROTAHRS_BUILD_BENCH)
  add_subdirectory(bench)
endif()
add_subdirectory(fuzz)
