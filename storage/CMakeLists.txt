# Durable files: atomic replacement, the installation calibration file.
add_library(rotahrs_storage
  atomic_file.cpp
  calibration_file.cpp)
target_link_libraries(rotahrs_storage PUBLIC rotahrs_estimator PRIVATE PkgConfig::TOMLPP)
