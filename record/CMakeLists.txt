# Binary record log (format, writer, reader) for record and replay.
add_library(rotahrs_record
  log_format.cpp
  log_writer.cpp
  log_reader.cpp
  replay.cpp)
target_link_libraries(rotahrs_record PUBLIC rotahrs_estimator rotahrs_flags Boost::boost)
