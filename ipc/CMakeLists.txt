# Outputs: the shared-memory snapshot (writer, C++ and C readers) and the
# Cyclone DDS topics, including ROS 2 sensor_msgs/msg/Imu. See
# docs/snapshot-layout.md and docs/dds.md.

# The snapshot alone needs no DDS: readers (the CLI, other processes) link only this.
add_library(rotahrs_snapshot
  snapshot.cpp
  snapshot_c.cpp
  snapshot_enums.cpp)
target_link_libraries(rotahrs_snapshot PUBLIC rotahrs_flags Boost::boost PRIVATE rt)

add_library(rotahrs_dds
  commands.cpp
  dds.cpp)
target_link_libraries(rotahrs_dds PUBLIC rotahrs_flags rotahrs_snapshot rotahrs_idl)

# For benchmarks and demos that start DDS themselves: the path of the
# loopback-only configuration every one of them must use.
add_library(rotahrs_dds_loopback INTERFACE)
target_compile_definitions(rotahrs_dds_loopback INTERFACE
  ROTAHRS_LOOPBACK_CONFIG="${PROJECT_SOURCE_DIR}/config/cyclonedds-loopback.xml")
