/* The C reader API used from plain C, as another language's FFI would.
 * Called by test_snapshot.cpp after it has published a known snapshot. */
#include <stdio.h>
#include <string.h>

#include "ipc/rotahrs_snapshot.h"

int rotahrs_c_reader_check(const char* name, char* error, unsigned long error_size);

int rotahrs_c_reader_check(const char* name, char* error, unsigned long error_size) {
  rotahrs_snapshot s;
  rotahrs_snapshot_core core;
  rotahrs_writer_info info;
  rotahrs_writer_info core_info;
  rotahrs_read_result r;
  rotahrs_reader* reader;
  rotahrs_reader* missing;

  if (rotahrs_reader_create("a/b", 0, 0) != NULL) {
    snprintf(error, error_size, "an invalid name was accepted");
    return 1;
  }
  missing = rotahrs_reader_create("rotahrs_test_no_such_segment", 0, 0);
  if (missing == NULL || rotahrs_reader_read(missing, &s, NULL) != ROTAHRS_READ_NO_WRITER) {
    snprintf(error, error_size, "a missing segment was not reported as no writer");
    rotahrs_reader_destroy(missing);
    return 1;
  }
  if (strcmp(rotahrs_reader_reason(missing), "no segment /dev/shm/rotahrs_test_no_such_segment") != 0) {
    snprintf(error, error_size, "reason for a missing segment: '%s'", rotahrs_reader_reason(missing));
    rotahrs_reader_destroy(missing);
    return 1;
  }
  rotahrs_reader_destroy(missing);

  reader = rotahrs_reader_create(name, 0, 0);
  if (reader == NULL) {
    snprintf(error, error_size, "rotahrs_reader_create('%s') failed", name);
    return 1;
  }
  memset(&s, 0, sizeof s);
  r = rotahrs_reader_read(reader, &s, &info);
  if (r != ROTAHRS_READ_OK || strcmp(rotahrs_read_result_name(r), "ok") != 0 ||
      strcmp(rotahrs_reader_reason(reader), "") != 0) {
    snprintf(error, error_size, "read: %s (%s)", rotahrs_read_result_name(r), rotahrs_reader_reason(reader));
    rotahrs_reader_destroy(reader);
    return 1;
  }
  /* The core read gives the same words as the whole one, with the same info. */
  memset(&core, 0, sizeof core);
  memset(&core_info, 0, sizeof core_info);
  r = rotahrs_reader_read_core(reader, &core, &core_info);
  if (r != ROTAHRS_READ_OK || core.t_ns != s.t_ns || core.output_count != s.output_count ||
      memcmp(core.q_d_n, s.q_d_n, sizeof core.q_d_n) != 0 || core.pitch_rad != s.pitch_rad ||
      core.roll_rad != s.roll_rad || core.heading_rad != s.heading_rad ||
      memcmp(core.w_nd_d_rad_s, s.w_nd_d_rad_s, sizeof core.w_nd_d_rad_s) != 0 || core.state != s.state ||
      core.status_flags != s.status_flags || core_info.generation != info.generation ||
      core_info.writer_pid != info.writer_pid) {
    snprintf(error, error_size, "core read: %s, t_ns %lld, state %llu, flags %llu", rotahrs_read_result_name(r),
             (long long)core.t_ns, (unsigned long long)core.state, (unsigned long long)core.status_flags);
    rotahrs_reader_destroy(reader);
    return 1;
  }
  if (rotahrs_reader_read_core(reader, NULL, NULL) != ROTAHRS_READ_NO_WRITER ||
      rotahrs_reader_read_core(NULL, &core, NULL) != ROTAHRS_READ_NO_WRITER) {
    snprintf(error, error_size, "a core read into NULL or from no reader did not say no writer");
    rotahrs_reader_destroy(reader);
    return 1;
  }
  rotahrs_reader_destroy(reader);
  if (s.t_ns != 1000 || s.heading_rad != 1.25 || s.state != ROTAHRS_STATE_RUNNING || s.imu_samples != 77 ||
      s.w_nd_d_rad_s[2] != 3.0 || s.status_flags != ROTAHRS_FLAG_GYRO_CAL || s.mode != ROTAHRS_MODE_FIXED ||
      info.generation < 1) {
    snprintf(error, error_size, "unexpected content: t_ns %lld heading %g state %llu imu_samples %llu",
             (long long)s.t_ns, s.heading_rad, (unsigned long long)s.state, (unsigned long long)s.imu_samples);
    return 1;
  }
  return 0;
}
