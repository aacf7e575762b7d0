# Pure computation: attitude maths, strapdown, vehicle attitude, calibration.
add_library(rotahrs_estimator
  strapdown.cpp
  ahrs.cpp
  alignment.cpp
  calibration.cpp
  table_gyro_cal.cpp
  attitude_ekf.cpp
  gyrocompass.cpp
  navigator.cpp)
target_link_libraries(rotahrs_estimator PUBLIC rotahrs_core rotahrs_motor)
