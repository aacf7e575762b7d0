# The bottom layer: frames, rotations and the Euler convention, and the
# fixed-size sample records that sensors, motor and estimator all exchange.
# Nothing here includes any other folder of the project.
add_library(rotahrs_core frames.cpp)
target_link_libraries(rotahrs_core PUBLIC rotahrs_flags Eigen3::Eigen)
