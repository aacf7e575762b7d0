# Sample records, the simulated rig (truth) and the sensor error models; the
# hardware backends (IIO) join here later.
add_library(rotahrs_sensors
  vehicle_motion.cpp
  sim_rig.cpp
  error_model.cpp)
target_link_libraries(rotahrs_sensors PUBLIC rotahrs_motor Boost::boost)
